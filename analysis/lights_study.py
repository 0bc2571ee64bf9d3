#!/usr/bin/python3
"""Many lights: forward, deferred and forward+ shading against the number of
point lights (traces/scenes/lights-*, from traces/scenes/many_lights.cpp).

    /usr/bin/python3 analysis/lights_study.py [--out docs/studies] [--gpusim build/gpusim]
                                              [--lights 1,8,32,128,256] [--captures lights-out]

For each technique and light count it takes the committed capture
(traces/scenes/lights-TECHNIQUE-32.trace) or captures one with
traces/capture.sh into --captures (Xvfb, apitrace and Mesa, as setup.sh
installs them), runs frames 1-3 at the approximate fidelity and default
config, and writes OUT/many-lights.csv, .png and .md: per technique and light
count, frame cycles, DRAM bytes, L2 bytes, bytes the ROP wrote to colour
targets, texture bytes through the L1s, and fragment-shader lane
instructions, per frame (mean over frames 1-3).

First-principles checks (the script exits non-zero if one fails): the
deferred G-buffer is three RGBA16F targets, 24 bytes a covered pixel written
by the ROP, against forward's 4 (one RGBA8 colour): the ROP's colour bytes in
deferred must be at least 24 per G-buffer pixel written; forward's shading
work grows linearly with the lights and deferred's lighting pass likewise,
while forward+ walks only each tile's list, so its shader work grows less
than forward's from the fewest to the most lights.
"""

import csv
import os
import subprocess

from study_common import ROOT, finish, run_gpusim, study_args

TECHNIQUES = ["forward", "deferred", "forwardplus"]


def capture(tech, n, out):
    name = f"lights-{tech}-{n}"
    committed = os.path.join(ROOT, "traces", "scenes", name + ".trace")
    if os.path.exists(committed):
        return committed
    trace = os.path.join(out, name + ".trace")
    if not os.path.exists(trace):
        subprocess.run([os.path.join(ROOT, "traces", "capture.sh"), "--frames", "4", "--out", out, "--manifest",
                        os.path.join(out, "manifest.tsv"), "program", name, "--",
                        os.path.join(ROOT, "build", "scenes", "many_lights"), tech, str(n), "4"], check=True)
    return trace


def run(gpusim, trace, out):
    return run_gpusim(gpusim, trace, os.path.join(out, "runs", os.path.basename(trace)[:-6]), "--frames", "1-3")


def main():
    args = study_args(__doc__, ("--lights", "1,8,32,128,256"), ("--captures", os.path.join(ROOT, "lights-out")))
    os.makedirs(args.captures, exist_ok=True)
    counts = [int(x) for x in args.lights.split(",")]
    rows, failures = [], []
    for tech in TECHNIQUES:
        for n in counts:
            r = run(args.gpusim, capture(tech, n, args.captures), args.out)
            fr = r["frames"][1:]
            k = len(fr)
            mean = lambda f: sum(f(x) for x in fr) / k
            bw = lambda x, level: sum(v if isinstance(v, (int, float)) else sum(v.values())
                                      for v in x["timing"]["bandwidth"][level].values())
            rows.append({
                "technique": tech, "lights": n,
                "frame_cycles": round(mean(lambda x: x["timing"]["core_cycles"])),
                "dram_bytes": round(mean(lambda x: bw(x, "dram_bytes"))),
                "l2_bytes": round(mean(lambda x: bw(x, "l2_bytes"))),
                "rop_color_bytes": round(mean(lambda x: x["timing"]["bandwidth"]["l1_bytes"].get("color", 0))),
                "texture_l1_bytes": round(mean(lambda x: x["timing"]["bandwidth"]["l1_bytes"].get("texture", 0))),
                "ps_lane_instructions": round(mean(lambda x: x["counters"]["ps_lane_instructions"])),
                "pixels_written": round(mean(lambda x: x["counters"]["pixels_written"])),
                "bottleneck": fr[-1]["timing"]["bottleneck"],
            })
    by = {(r["technique"], r["lights"]): r for r in rows}
    for n in counts:
        d, f = by[("deferred", n)], by[("forward", n)]
        # Deferred writes each covered pixel to three G-buffer targets and the
        # final image: pixels_written counts every target write.
        gbuffer_px = (d["pixels_written"] - 160 * 120) / 3
        if d["rop_color_bytes"] < 24 * gbuffer_px * 0.99:
            failures.append(f"{n} lights: deferred's ROP wrote {d['rop_color_bytes']} colour bytes for "
                            f"{gbuffer_px:.0f} G-buffer pixels, under 24 a pixel")
    lo, hi = min(counts), max(counts)
    growth = {t: by[(t, hi)]["ps_lane_instructions"] / by[(t, lo)]["ps_lane_instructions"] for t in TECHNIQUES}
    if lo != hi and growth["forwardplus"] >= growth["forward"]:
        failures.append(f"forward+ shader work grows {growth['forwardplus']:.1f}x, not less than forward's {growth['forward']:.1f}x")
    with open(os.path.join(args.out, "many-lights.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, (key, label) in zip(axes, [("frame_cycles", "frame cycles"), ("dram_bytes", "DRAM bytes per frame"),
                                        ("l2_bytes", "L2 bytes per frame")]):
        for t in TECHNIQUES:
            ax.plot(counts, [by[(t, n)][key] for n in counts], marker="o", label=t)
        ax.set_xscale("log", base=2)
        ax.set_xlabel("point lights")
        ax.set_title(label)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "many-lights.png"), dpi=100)

    md = ["# Forward, deferred and forward+ shading with many lights", "",
          "Regenerate: `/usr/bin/python3 analysis/lights_study.py` (captures of `traces/scenes/many_lights.cpp` at "
          "160x120, OpenGL 3.3 core: the 32-light ones are committed, the others are made with `traces/capture.sh` into "
          "`lights-out/`; frames 1-3, approximate fidelity, default config; figures are per frame).", "",
          "| technique | lights | frame cycles | DRAM bytes | L2 bytes | ROP colour bytes | texture L1 bytes | shader lane instructions | bottleneck |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['technique']} | {r['lights']} | {r['frame_cycles']} | {r['dram_bytes']} | {r['l2_bytes']} | "
                  f"{r['rop_color_bytes']} | {r['texture_l1_bytes']} | {r['ps_lane_instructions']} | {r['bottleneck']} |")
    md += ["", "![many lights](many-lights.png)", ""]
    cross = next((n for n in counts if by[("deferred", n)]["frame_cycles"] < by[("forward", n)]["frame_cycles"]), None)
    g = 160 * 120 * 3 * 8
    text = ("First principles: the G-buffer is three RGBA16F targets, 24 bytes a pixel: at 160x120 at most "
            f"{g} bytes written and read back a frame (here fewer: only covered pixels are written; the background is "
            "cleared). At 1920x1080 and 60 frames a second the same G-buffer is 1920 x 1080 x 24 x 60 = "
            f"{1920 * 1080 * 24 * 60 / 1e9:.1f} GB/s written and as much read. The seed's \"1920x1080, RGBA, 4 MRTs, "
            "60 FPS ... up to 15 GB\" fits four RGBA32F targets (64 bytes a pixel) written and read once, "
            f"1920 x 1080 x 64 x 60 x 2 = {1920 * 1080 * 64 * 60 * 2 / 1e9:.1f} GB/s; four RGBA8 ones would be "
            f"{1920 * 1080 * 16 * 60 * 2 / 1e9:.1f} GB/s. "
            f"Measured: deferred's ROP writes {by[('deferred', lo)]['rop_color_bytes']} colour bytes a frame against "
            f"forward's {by[('forward', lo)]['rop_color_bytes']}, and its lighting pass reads them back through the "
            f"texture L1s ({by[('deferred', lo)]['texture_l1_bytes']} bytes against forward's "
            f"{by[('forward', lo)]['texture_l1_bytes']}). ")
    text += (f"Shader work from {lo} to {hi} lights grows {growth['forward']:.1f}x for forward, "
             f"{growth['deferred']:.1f}x for deferred and {growth['forwardplus']:.1f}x for forward+, which walks only "
             "its tile's list. ")
    if cross:
        text += (f"Deferred's frame is shorter than forward's from {cross} lights on: it shades each pixel once, where "
                 "forward shades every fragment the depth test lets through, overdraw included.")
    else:
        text += "Deferred never beats forward here: with so little overdraw, forward shades few pixels twice."
    if len(counts) > 1:
        prev = counts[-2]
        jump = by[("forward", hi)]["l2_bytes"] / by[("forward", prev)]["l2_bytes"]
        if jump > 2:
            text += (f" From {prev} to {hi} lights the L2 traffic jumps ({jump:.1f}x for forward): the light table's "
                     f"texels (a {hi}x2 RGBA32F texture in 8x8-texel tiles, {hi // 8} tiles) no longer stay in the "
                     "16 KiB texture L1s beside everything else each pixel reads, so each pixel's loop refetches "
                     "them from the L2.")
    md += [text, ""]
    finish(os.path.join(args.out, "many-lights.md"), md, failures, "lights_study")


if __name__ == "__main__":
    main()
