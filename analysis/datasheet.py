#!/usr/bin/python3
"""The measured datasheet: runs the microbenchmark captures
(traces/microbench, from traces/scenes/microbench.cpp) under each built-in
config and writes, per block, the peak the config states, the rate the
model reaches and their ratio, plus the texture latency and the warps it
takes to hide it.

    /usr/bin/python3 analysis/datasheet.py                    # every built-in config: docs/datasheet.md
    /usr/bin/python3 analysis/datasheet.py --check tiny       # the checks the tests run

Each benchmark is built so that one block is the limit (the mode list is in
traces/scenes/microbench.cpp). A rate is work counted by the model over the
time the benchmark's draws added to their frames (`own_core_cycles`, frames
1 and 2; frame 0 is a clear), so launch, fill and drain are in it, as they
are on hardware. Expected figures are the config's (report.json's `config`),
and for the near caches (texture and vertex L1, ROP caches) the model's
fixed 4 lookups a clock. Where the config itself implies a lower bound (the
shader cores' issue rate feeding the ROP or the texture unit; Little's law
for misses in flight, with the round trip from the config and, for DRAM,
the measured read latency) the benchmark is expected to reach that bound
instead, and the datasheet says so. With --check, every rate must be within
10% of what it should reach, or the benchmark must carry the reason it
cannot at that config (REASONS below); the run fails otherwise. The latency
is checked against its derivation too.
"""

import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIGS = ["default", "desktop", "mobile", "tiny"]
NEAR_PORTS = 4  # lookups a clock of the near caches (model/config/gpu_params.cpp kNearPorts)
FRAMES = (1, 2)
TOLERANCE = 0.10

# Benchmarks that cannot reach their peak at a config, and why (checked: a
# reason is only accepted for a rate that is short of the peak).
REASONS = {
    ("depth", "tiny"): (
        "the rasterizer waits for each primitive's early-Z depth lines, and tiny's 2 KiB depth "
        "cache runs out of MSHRs (depth_cache.stall.mshr_full) on a 16 KiB depth buffer"),
    ("tex-nearest", "tiny"): (
        "the lookups' sum is a chain of adds on texture results: the latency of a texture read "
        "(below) takes about 36 warps to hide and a core holds 8, so the cores stall on "
        "dependencies and texture results a third of the time"),
    ("l1", "tiny"): (
        "as tex-nearest: the fetches' sum waits on texture results that 8 warps a core do not "
        "hide, so the cores issue at three quarters of their rate"),
    ("triangles", "tiny"): (
        "the first draw of a frame fetches its 24 KiB of vertices from DRAM (they and the "
        "frame's 16 KiB clear do not both fit tiny's 32 KiB L2): vertex_fetch.stall.memory"),
    ("vertices", "tiny"): (
        "Little's law barely allows the peak: the vertex L1's 32 MSHRs of 64 bytes per 31-cycle "
        "L2 round trip are 66 bytes a clock against the 64 two vertices need, and the L2's "
        "ports and queue make the round trip longer (vertex_l1.stall.mshr_full)"),
}


def cfg_int(c, k):
    return int(c[k])


def draws_of(r):
    out = []
    for f in r["frames"]:
        if f["index"] in FRAMES:
            out.extend(f["draws"])
    return out


def own_cycles(draws):
    return sum(d["timing"]["own_core_cycles"] for d in draws)


def counter(draws, name):
    return sum(d["counters"][name] for d in draws)


def frame_stat(r, path):
    """Sum over FRAMES of a field of each frame's timing, by path."""
    total = 0
    for f in r["frames"]:
        if f["index"] in FRAMES:
            x = f["timing"]
            for p in path:
                x = x[p]
            total += x
    return total


def per_draw_rate(name, per_core=False):
    def rate(r, c):
        ds = draws_of(r)
        x = counter(ds, name) / own_cycles(ds)
        return x / cfg_int(c, "gpu.cores") if per_core else x

    return rate


def shader_lanes(cls):
    # Warp instructions of the class over the frames, times the warp width
    # (the benchmarks' warps are full), per core per clock.
    def rate(r, c):
        ds = draws_of(r)
        instr = frame_stat(r, ("shader", "instructions", cls))
        return instr * cfg_int(c, "gpu.warp_width") / own_cycles(ds) / cfg_int(c, "gpu.cores")

    return rate


def texture_bytes(level):
    def rate(r, c):
        ds = draws_of(r)
        line = cfg_int(c, "tex.l1.line_bytes")
        if level == "l1":
            lines = frame_stat(r, ("texture", "nearest", "lines_requested"))
            return lines * line / own_cycles(ds) / cfg_int(c, "gpu.cores")
        if level == "l2":
            return frame_stat(r, ("bandwidth", "l2_bytes", "texture")) / own_cycles(ds)
        dram = 0
        for f in r["frames"]:
            if f["index"] in FRAMES:
                dram += sum(v for v in f["timing"]["bandwidth"]["dram_bytes"]["texture"].values())
        # Bytes per core clock over the draws' time, as GB/s.
        return dram / own_cycles(ds) * cfg_int(c, "gpu.core_clock_mhz") / 1000.0

    return rate


def fragment_instructions(r):
    """Fragment shader instructions a pixel (a warp's instructions, full warps)."""
    ds = draws_of(r)
    return counter(ds, "ps_lane_instructions") / counter(ds, "ps_invocations")


def l1_bytes_per_pixel(r):
    ds = draws_of(r)
    lines = frame_stat(r, ("texture", "nearest", "lines_requested"))
    return lines * int(r["config"]["tex.l1.line_bytes"]) / counter(ds, "ps_invocations")


def issue_bound(per_pixel=1.0, per_core=False):
    """The shader cores' issue rate as a bound on a per-pixel figure (a
    number, or a function of the report): a core issues gpu.issue_width
    warp instructions a clock, and a warp of gpu.warp_width pixels takes the
    fragment shader's instructions."""

    def bound(r, c):
        i = fragment_instructions(r)
        k = per_pixel(r) if callable(per_pixel) else per_pixel
        cores = 1 if per_core else cfg_int(c, "gpu.cores")
        px = cores * cfg_int(c, "gpu.issue_width") * cfg_int(c, "gpu.warp_width") / i
        return px * k, (f"the cores issue {i:.1f} fragment instructions a pixel: "
                                f"{px:.3g} pixels/clock{'/core' if per_core else ''}")

    return bound


def mshr_bound(mshrs_key, latency, bytes_per_unit=1.0, per_core=False, what="lines"):
    """Little's law: at most `mshrs` lines in flight per round trip."""

    def bound(r, c):
        lat, lat_why = latency(r, c)
        n = cfg_int(c, mshrs_key) * (1 if per_core else cfg_int(c, "gpu.cores"))
        line = cfg_int(c, "l2.line_bytes")
        b = n * line / lat / bytes_per_unit
        return b, (f"Little's law: {n} {mshrs_key} misses of {line} bytes per {lat:.0f}-cycle "
                   f"round trip ({lat_why})")

    return bound


def l2_round_trip(r, c):
    return cfg_int(c, "l2.latency") + 1, "l2.latency + the L1's cycle"


def dram_round_trip(r, c):
    st = r["timing"]["statistics"]
    mem = st["dram.read_latency_sum"] / st["dram.read_latency_count"]
    core = mem * cfg_int(c, "gpu.core_clock_mhz") / (1e6 / float(c["dram.tck_ps"]))
    return (cfg_int(c, "l2.latency") + 1 + core,
            f"l2.latency + the L1's cycle + the measured DRAM read latency, {core:.0f} cycles")


def dram_peak(r, c):
    return r["timing"]["bandwidth"]["dram_peak_gbps"]


def reject_rate(r, c):
    ds = draws_of(r)
    # Draw 0 of each frame is the occluder; the 8 behind it are rejected.
    behind = [d for i, d in enumerate(ds) if i % 9 != 0]
    return counter(behind, "rs_quads") / own_cycles(behind)


BENCHES = [
    # name, block, what, unit, measured(report, config), peak(config), derivation
    ("fill", "rop", "colour writes", "pixels/clock", per_draw_rate("pixels_written"),
     lambda c: cfg_int(c, "rop.pixels_per_clock"), "rop.pixels_per_clock"),
    ("blend", "rop", "blended colour writes", "pixels/clock", per_draw_rate("pixels_blended"),
     lambda c: cfg_int(c, "rop.blend_pixels_per_clock"), "rop.blend_pixels_per_clock"),
    ("depth", "raster", "early depth tests (passing, writing)", "pixels/clock",
     per_draw_rate("early_z_tests"),
     lambda c: 4 * min(cfg_int(c, "raster.early_z_quads_per_clock"),
                       cfg_int(c, "raster.quads_per_clock")),
     "4 x min(raster.early_z_quads_per_clock, raster.quads_per_clock)"),
    ("reject", "raster", "quads rejected by hierarchical Z", "quads/clock", reject_rate,
     lambda c: min(cfg_int(c, "raster.hiz_quads_per_clock"), cfg_int(c, "raster.quads_per_clock")),
     "min(raster.hiz_quads_per_clock, raster.quads_per_clock): every quad is traversed"),
    ("tex-nearest", "texture", "texels, nearest", "texels/clock/core",
     per_draw_rate("tex_nearest_texels", True), lambda c: cfg_int(c, "tex.texels_per_clock"),
     "tex.texels_per_clock"),
    ("tex-bilinear", "texture", "texels, bilinear", "texels/clock/core",
     per_draw_rate("tex_bilinear_texels", True), lambda c: cfg_int(c, "tex.texels_per_clock"),
     "tex.texels_per_clock"),
    ("tex-trilinear", "texture", "texels, trilinear", "texels/clock/core",
     per_draw_rate("tex_trilinear_texels", True), lambda c: cfg_int(c, "tex.texels_per_clock"),
     "tex.texels_per_clock"),
    ("tex-aniso", "texture", "texels, anisotropic", "texels/clock/core",
     per_draw_rate("tex_anisotropic_texels", True), lambda c: cfg_int(c, "tex.texels_per_clock"),
     "tex.texels_per_clock"),
    ("triangles", "raster", "triangles set up", "triangles/clock", per_draw_rate("rs_triangles"),
     lambda c: min(float(c["raster.triangles_per_clock"]), float(c["clip.primitives_per_clock"])),
     "min(raster.triangles_per_clock, clip.primitives_per_clock)"),
    ("vertices", "vertex_fetch", "vertices fetched (2 attributes each)", "vertices/clock",
     per_draw_rate("vs_invocations"),
     lambda c: min(cfg_int(c, "vertex.attributes_per_clock") / 2.0,
                   3 * float(c["clip.primitives_per_clock"])),
     "min(vertex.attributes_per_clock / 2, 3 x clip.primitives_per_clock)"),
    ("alu", "shader", "ALU lane operations", "lanes/clock/core", shader_lanes("alu"),
     lambda c: min(cfg_int(c, "shader.alu_lanes"),
                   cfg_int(c, "gpu.issue_width") * cfg_int(c, "gpu.warp_width")),
     "min(shader.alu_lanes, gpu.issue_width x gpu.warp_width)"),
    ("sfu", "shader", "SFU lane operations", "lanes/clock/core", shader_lanes("sfu"),
     lambda c: min(cfg_int(c, "shader.sfu_lanes"),
                   cfg_int(c, "gpu.issue_width") * cfg_int(c, "gpu.warp_width")),
     "min(shader.sfu_lanes, gpu.issue_width x gpu.warp_width)"),
    ("l1", "texture L1", "bytes served (1 KiB working set)", "bytes/clock/core",
     texture_bytes("l1"), lambda c: NEAR_PORTS * cfg_int(c, "tex.l1.line_bytes"),
     "4 lookups/clock x tex.l1.line_bytes"),
    ("l2", "L2", "texture bytes served (24 KiB working set)", "bytes/clock",
     texture_bytes("l2"),
     lambda c: cfg_int(c, "l2.requests_per_clock") * cfg_int(c, "l2.line_bytes"),
     "l2.requests_per_clock x l2.line_bytes"),
    ("l2-large", "L2", "texture bytes served (256 KiB working set)", "bytes/clock",
     texture_bytes("l2"),
     lambda c: cfg_int(c, "l2.requests_per_clock") * cfg_int(c, "l2.line_bytes"),
     "l2.requests_per_clock x l2.line_bytes"),
    ("dram", "DRAM", "texture bytes read (8 MiB working set, streamed)", "GB/s",
     texture_bytes("dram"), None, "the DRAM preset's peak x channels"),
]


# Bounds below the peak that the config itself implies (the block feeding
# the measured one, or the misses its MSHRs can keep in flight), by benchmark.
BOUNDS = {
    "fill": issue_bound(),
    "blend": issue_bound(),
    "depth": issue_bound(),
    "tex-nearest": issue_bound(8.0, per_core=True),  # 8 lookups of 1 texel a pixel
    "l1": issue_bound(l1_bytes_per_pixel, per_core=True),
    "vertices": mshr_bound("vertex.l1.mshrs", l2_round_trip, bytes_per_unit=32.0, per_core=True),
    "l2": [mshr_bound("tex.l1.mshrs", l2_round_trip), issue_bound(8.0 * 64)],
    "l2-large": [mshr_bound("tex.l1.mshrs", l2_round_trip), issue_bound(8.0 * 64)],
    "dram": [mshr_bound("tex.l1.mshrs", dram_round_trip), issue_bound(8.0 * 64)],
}


def lowest_bound(name, r, c):
    b = BOUNDS.get(name)
    if b is None:
        return None, None
    found = [f(r, c) for f in (b if isinstance(b, list) else [b])]
    if name == "dram":  # bytes/clock to GB/s
        found = [(v * cfg_int(c, "gpu.core_clock_mhz") / 1000.0, w) for v, w in found]
    return min(found, key=lambda x: x[0])


GPUSIM = os.path.join(ROOT, "build/gpusim")


def run(trace, config, out, extra=()):
    os.makedirs(out, exist_ok=True)
    cmd = [GPUSIM, "run", trace, "-q", "-o", out, "--config", config,
           "--fidelity", "detailed", *extra]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"datasheet.py: {' '.join(cmd)} failed:\n{p.stderr}")
    return json.load(open(os.path.join(out, "report.json")))


def working_set_level(name, c):
    """Where the l1/l2/dram benchmark's working set lives at this config."""
    ws = {"l1": 1024, "l2": 24 * 1024, "l2-large": 256 * 1024, "dram": 8 << 20}[name]
    if ws <= cfg_int(c, "tex.l1.size_kb") * 1024:
        return "l1"
    if ws <= cfg_int(c, "l2.size_kb") * 1024:
        return "l2"
    return "dram"


def latency(r, c):
    """Cycles per dependent texture read: the second draw's 48-read chain less
    the first's 16, over the 32 reads between, in one warp."""
    ds = draws_of(r)
    d16 = [d for i, d in enumerate(ds) if i % 2 == 0]
    d48 = [d for i, d in enumerate(ds) if i % 2 == 1]
    per_read = (own_cycles(d48) - own_cycles(d16)) / (32.0 * len(d48))
    # The chain's instructions between reads: every op after the fetch that
    # the next address waits on, at its latency (ALU ops in the loop body).
    alu16 = sum(d["counters"]["ps_alu"] for d in d16)
    alu48 = sum(d["counters"]["ps_alu"] for d in d48)
    warps = sum(d["counters"]["ps_warps"] for d in d48) // len(d48)
    alu_per_read = (alu48 - alu16) / (32.0 * len(d48) * warps)
    texels_per_warp = cfg_int(c, "gpu.warp_width")  # texelFetch: one texel a lane
    issue = -(-texels_per_warp // cfg_int(c, "tex.texels_per_clock"))
    tex_path = issue + cfg_int(c, "tex.latency") + 1  # filter issue, pipeline, L1 hit
    return {
        "measured_cycles": per_read,
        "texture_path_cycles": tex_path,
        "alu_ops_per_read": alu_per_read,
        "alu_latency": cfg_int(c, "shader.alu_latency"),
        # Warps that keep the texture unit busy: each read occupies it `issue`
        # cycles and its result returns `per_read` cycles later.
        "warps_to_hide": per_read / issue,
        "warps_per_core": cfg_int(c, "gpu.warps_per_core"),
    }


def measure(config, out_root):
    results = []
    base = os.path.join(ROOT, "traces/microbench")
    for name, block, what, unit, measured, peak, derivation in BENCHES:
        r = run(os.path.join(base, f"microbench-{name}.trace"), config,
                os.path.join(out_root, config, name))
        c = r["config"]
        m = measured(r, c)
        p = dram_peak(r, c) if peak is None else peak(c)
        level = working_set_level(name, c) if name in ("l1", "l2", "l2-large", "dram") else None
        bound, why = lowest_bound(name, r, c)
        expected = min(p, bound) if bound is not None else p
        results.append({"name": name, "block": block, "what": what, "unit": unit,
                        "peak": p, "bound": bound if bound is not None and bound < p else None,
                        "bound_why": why if bound is not None and bound < p else None,
                        "expected": expected, "measured": m, "ratio": m / p,
                        "of_expected": m / expected, "derivation": derivation, "level": level})
    # One draw in the pipe at a time: the two chains' warps must not overlap.
    r = run(os.path.join(base, "microbench-latency.trace"), config,
            os.path.join(out_root, config, "latency"), ["--set", "cp.draws_in_flight=1"])
    return results, latency(r, r["config"])


def check(config, results, lat):
    bad = []
    for x in results:
        reason = REASONS.get((x["name"], config))
        expected_level = {"l1": "l1", "l2": "l2", "l2-large": "l2", "dram": "dram"}.get(x["name"])
        if expected_level and x["level"] != expected_level:
            reason = reason or (f"its working set lives in the {x['level']} at this config")
        ok = abs(x["of_expected"] - 1.0) <= TOLERANCE
        if ok and reason and (x["name"], config) in REASONS:
            bad.append(f"{x['name']}: within {TOLERANCE:.0%} of what it should reach, but REASONS "
                       f"says it cannot ({reason}): remove the reason")
        elif not ok and not reason:
            against = (f"the bound {x['bound']:.3g} ({x['bound_why']})" if x["bound"] else
                       f"the configured {x['peak']:.3g} ({x['derivation']})")
            bad.append(f"{x['name']}: {x['measured']:.3g} {x['unit']} is "
                       f"{x['of_expected']:.1%} of {against}")
    # The dependent read: at least the texture path, at most the texture path
    # plus every ALU op of the loop body at its latency (all of them serial).
    lo = lat["texture_path_cycles"]
    hi = lo + lat["alu_ops_per_read"] * lat["alu_latency"]
    if not lo <= lat["measured_cycles"] <= hi:
        bad.append(f"latency: {lat['measured_cycles']:.1f} cycles per dependent read, outside "
                   f"[{lo}, {hi:.0f}] (the texture path {lo}; plus "
                   f"{lat['alu_ops_per_read']:.1f} ALU ops x {lat['alu_latency']})")
    return bad


def markdown(all_results):
    lines = [
        "# The modelled GPU's datasheet, measured",
        "",
        "Written by `analysis/datasheet.py` from the microbenchmark captures in",
        "`traces/microbench` (the modes of `traces/scenes/microbench.cpp`), run at the detailed",
        "level under each built-in config. *Peak* is what the config states (the derivation",
        "names the parameters), *measured* is the work the model counted over the time the",
        "benchmark's draws added to frames 1 and 2 (launch, fill and drain included), and",
        "*ratio* is measured over peak. `l1`, `l2` and `dram` read one cache line per texel",
        "over a working set of 1 KiB, 24 KiB and 8 MiB; *level* says where that set lives at",
        "the config, so a ratio there is against that level's peak only when it matches.",
        "",
    ]
    for config, (results, lat) in all_results.items():
        lines += [f"## {config}", "", "| benchmark | block | measures | peak | measured | ratio | "
                  "peak from | below the peak because |", "|---|---|---|---:|---:|---:|---|---|"]
        for x in results:
            lvl = f" (in {x['level']})" if x["level"] else ""
            why = []
            if x["bound"]:
                why.append(f"bound {x['bound']:.3g} ({x['of_expected']:.0%} of it): "
                           f"{x['bound_why']}")
            reason = REASONS.get((x["name"], config))
            if reason:
                why.append(reason)
            lines.append(f"| {x['name']} | {x['block']} | {x['what']}{lvl} | {x['peak']:.3g} "
                         f"{x['unit']} | {x['measured']:.3g} | {x['ratio']:.0%} | "
                         f"{x['derivation']} | {'; '.join(why)} |")
        hi = lat["texture_path_cycles"] + lat["alu_ops_per_read"] * lat["alu_latency"]
        lines += ["", f"Dependent texture read (one warp, L1 hits, one draw in the pipe): "
                  f"**{lat['measured_cycles']:.1f} cycles** per read: the texture path "
                  f"{lat['texture_path_cycles']} cycles (issue, `tex.latency`, the L1 hit) plus "
                  f"the address arithmetic between reads ({lat['alu_ops_per_read']:.1f} ALU ops "
                  f"a read, {hi:.0f} cycles were all of them serial at `shader.alu_latency` "
                  f"{lat['alu_latency']}). Hiding it takes **{lat['warps_to_hide']:.1f} warps** "
                  f"per core (the latency over the cycles a read occupies the texture unit); a "
                  f"core holds {lat['warps_per_core']}.", ""]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", metavar="CONFIG",
                    help="measure at one config and fail on a rate off its peak without a reason")
    ap.add_argument("--out", default=os.path.join(ROOT, "datasheet-out"),
                    help="run folders (default: datasheet-out/)")
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs/datasheet.md"))
    ap.add_argument("--gpusim", default=GPUSIM, help="the gpusim binary (default build/gpusim)")
    a = ap.parse_args()
    globals()["GPUSIM"] = a.gpusim
    if a.check:
        results, lat = measure(a.check, a.out)
        for x in results:
            print(f"{x['name']:14} {x['measured']:9.3g} / {x['peak']:9.3g} {x['unit']:18} "
                  f"{x['ratio']:6.1%}" + (f"  (in {x['level']})" if x["level"] else "") +
                  (f"  bound {x['bound']:.3g}: {x['of_expected']:.1%}" if x["bound"] else ""))
        print(f"latency        {lat['measured_cycles']:.1f} cycles per dependent read, "
              f"{lat['warps_to_hide']:.1f} warps to hide it")
        bad = check(a.check, results, lat)
        for b in bad:
            print(f"datasheet.py: {a.check}: {b}", file=sys.stderr)
        return 1 if bad else 0
    all_results = {c: measure(c, a.out) for c in CONFIGS}
    with open(a.doc, "w") as f:
        f.write(markdown(all_results))
    print(f"wrote {a.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
