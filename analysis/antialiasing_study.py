#!/usr/bin/python3
"""Antialiasing study: 4x MSAA against 4x SSAA (rendering at 2x2 the
resolution and downsampling), and 4x MSAA with a deferred G-buffer, on the
same scene (traces/scenes/antialiasing-*, from
traces/scenes/antialiasing.cpp).

    /usr/bin/python3 analysis/antialiasing_study.py [--out docs/studies] [--gpusim build/gpusim]

Runs each capture's drawn frames (1-3; frame 0 is a clear) at the approximate
fidelity under the default config and writes OUT/antialiasing.csv, .png and
.md: per method and frame (mean of frames 1-3), frame cycles, DRAM and L2
bytes, the bytes the ROP moved for colour and depth, texture L1 bytes,
fragment shader invocations and lane instructions, covered samples, colour
writes, and PSNR against llvmpipe's frames, with ratios to the method without
antialiasing (the forward ones to `none`, msaa4-deferred to `deferred`).

First-principles checks (the script exits non-zero if one fails):
  MSAA shades each covered pixel once, so its invocations are none's plus
  the pixels only edge samples reach (at most 1.3x); SSAA shades every sample
  of a 2x2-larger image (3.8x-4.2x); both write colour and test depth per
  sample (3.8x-4.2x none's colour writes); every colour write is at least its
  4 bytes (RGBA8) of ROP colour traffic, and every G-buffer sample write of
  msaa4-deferred at least its share of 20 bytes (RGBA16F position and normal,
  RGBA8 albedo).
"""

import csv
import os

from study_common import ROOT, finish, psnr, run_gpusim, study_args

METHODS = ["none", "msaa4", "ssaa4", "deferred", "msaa4-deferred"]
BASE = {"none": "none", "msaa4": "none", "ssaa4": "none", "deferred": "deferred", "msaa4-deferred": "deferred"}
FRAMES = [1, 2, 3]
W, H = 160, 120


def main():
    args = study_args(__doc__)
    rows, failures = [], []
    for m in METHODS:
        trace = os.path.join(ROOT, "traces", "scenes", f"antialiasing-{m}.trace")
        run_dir = os.path.join(args.out, "runs", f"antialiasing-{m}")
        r = run_gpusim(args.gpusim, trace, run_dir, "--frames", "1-3")
        l2_kb = int(r["config"]["l2.size_kb"])
        fr = [x for x in r["frames"] if x["index"] in FRAMES]
        mean = lambda f: round(sum(f(x) for x in fr) / len(fr))
        bw = lambda x, level: sum(v if isinstance(v, (int, float)) else sum(v.values())
                                  for v in x["timing"]["bandwidth"][level].values())
        l1 = lambda x, client: x["timing"]["bandwidth"]["l1_bytes"].get(client, 0)
        rows.append({
            "method": m,
            "frame_cycles": mean(lambda x: x["timing"]["core_cycles"]),
            "dram_bytes": mean(lambda x: bw(x, "dram_bytes")),
            "l2_bytes": mean(lambda x: bw(x, "l2_bytes")),
            "rop_color_bytes": mean(lambda x: l1(x, "color")),
            "rop_depth_bytes": mean(lambda x: l1(x, "depth")),
            "texture_l1_bytes": mean(lambda x: l1(x, "texture")),
            "ps_invocations": mean(lambda x: x["counters"]["ps_invocations"]),
            "ps_lane_instructions": mean(lambda x: x["counters"]["ps_lane_instructions"]),
            "samples_covered": mean(lambda x: x["counters"]["rs_samples"]),
            "color_writes": mean(lambda x: x["counters"]["pixels_written"]),
            "bottleneck": fr[-1]["timing"]["bottleneck"],
            "psnr_llvmpipe_db": psnr(run_dir, os.path.join(ROOT, "traces", "scenes", f"antialiasing-{m}", "llvmpipe"),
                                     FRAMES),
        })
    by = {r["method"]: r for r in rows}
    keys = ["frame_cycles", "dram_bytes", "l2_bytes", "rop_color_bytes", "rop_depth_bytes", "ps_invocations",
            "ps_lane_instructions", "color_writes"]
    for r in rows:
        b = by[BASE[r["method"]]]
        for k in keys:
            r[k + "_ratio"] = round(r[k] / b[k], 3) if b[k] else ""

    def check(cond, what):
        if not cond:
            failures.append(what)

    msaa, ssaa = by["msaa4"], by["ssaa4"]
    check(1.0 <= msaa["ps_invocations_ratio"] <= 1.3, f"msaa4 shades {msaa['ps_invocations_ratio']}x none's invocations")
    check(3.8 <= ssaa["ps_invocations_ratio"] <= 4.2, f"ssaa4 shades {ssaa['ps_invocations_ratio']}x none's invocations")
    for r in (msaa, ssaa):
        check(3.8 <= r["color_writes_ratio"] <= 4.2, f"{r['method']} writes {r['color_writes_ratio']}x none's colour")
    for r in rows[:3]:
        check(r["rop_color_bytes"] >= 4 * r["color_writes"] * 0.99,
              f"{r['method']}: {r['rop_color_bytes']} ROP colour bytes for {r['color_writes']} writes")
    md_ = by["msaa4-deferred"]
    gsamples = (md_["color_writes"] - W * H) / 3  # the lighting pass writes each window pixel once
    check(md_["rop_color_bytes"] >= 20 * gsamples * 0.99,
          f"msaa4-deferred: {md_['rop_color_bytes']} ROP colour bytes for {gsamples:.0f} G-buffer samples")

    with open(os.path.join(args.out, "antialiasing.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    metrics = [("frame_cycles", "frame cycles"), ("ps_invocations", "shader invocations"),
               ("ps_lane_instructions", "shader lane instr."), ("color_writes", "colour writes"),
               ("rop_color_bytes", "ROP colour bytes"), ("rop_depth_bytes", "ROP depth bytes"),
               ("l2_bytes", "L2 bytes"), ("dram_bytes", "DRAM bytes")]
    fig, ax = plt.subplots(figsize=(11, 4))
    shown = ["msaa4", "ssaa4", "msaa4-deferred"]
    width = 0.8 / len(shown)
    for i, m in enumerate(shown):
        ax.bar([j + i * width for j in range(len(metrics))], [by[m][k + "_ratio"] or 0 for k, _ in metrics], width,
               label=f"{m} / {BASE[m]}")
    ax.set_xticks([j + 0.4 - width / 2 for j in range(len(metrics))])
    ax.set_xticklabels([n for _, n in metrics], rotation=20, fontsize=8)
    ax.axhline(1.0, color="black", lw=0.8)
    ax.set_title("4x antialiasing: cost against the same method without it")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "antialiasing.png"), dpi=100)

    md = ["# MSAA against SSAA, and MSAA with a deferred G-buffer", "",
          "Regenerate: `/usr/bin/python3 analysis/antialiasing_study.py` (the captures are "
          "`traces/scenes/antialiasing-{none,msaa4,ssaa4,deferred,msaa4-deferred}.trace`, from "
          "`traces/scenes/antialiasing.cpp`: a ground plane, five spheres and a turning wheel of thin spokes at 160x120, "
          "OpenGL 3.3 core; frames 1-3, approximate fidelity, default config; figures are per frame, ratios against "
          "`none` for the forward methods and against `deferred` for msaa4-deferred).", "",
          "| method | frame cycles | DRAM bytes | L2 bytes | ROP colour bytes | ROP depth bytes | texture L1 bytes | "
          "shader invocations | shader lane instructions | samples covered | colour writes | bottleneck | PSNR vs llvmpipe |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rat = lambda k: f" ({r[k + '_ratio']}x)" if r["method"] != BASE[r["method"]] and r[k + "_ratio"] != "" else ""
        md.append(f"| {r['method']} | {r['frame_cycles']}{rat('frame_cycles')} | {r['dram_bytes']}{rat('dram_bytes')} | "
                  f"{r['l2_bytes']}{rat('l2_bytes')} | {r['rop_color_bytes']}{rat('rop_color_bytes')} | "
                  f"{r['rop_depth_bytes']}{rat('rop_depth_bytes')} | {r['texture_l1_bytes']} | "
                  f"{r['ps_invocations']}{rat('ps_invocations')} | {r['ps_lane_instructions']}{rat('ps_lane_instructions')} | "
                  f"{r['samples_covered']} | {r['color_writes']}{rat('color_writes')} | {r['bottleneck']} | "
                  f"{r['psnr_llvmpipe_db']} |")
    md += ["", "![antialiasing](antialiasing.png)", ""]
    storage = W * H * 4 * (4 + 4)
    text = ("First principles: 4x MSAA and 4x SSAA store the same number of samples, 4 per pixel of colour (RGBA8) and "
            f"depth (24-bit in 32): {W} x {H} x 4 x 8 = {storage} bytes of targets a frame at this size, "
            f"{1920 * 1080 * 4 * 8 / 2**20:.0f} MiB at 1920x1080, and both test depth and write colour per sample; "
            "what differs is the shading. SSAA runs the fragment shader once a sample, MSAA once a pixel (plus the "
            "pixels that only an edge's samples reach) and copies the result to each covered sample. Measured: MSAA "
            f"shades {msaa['ps_invocations_ratio']}x none's invocations where SSAA shades {ssaa['ps_invocations_ratio']}x, "
            f"while both write {msaa['color_writes_ratio']}x and {ssaa['color_writes_ratio']}x the colour samples and "
            f"move {msaa['rop_color_bytes_ratio']}x and {ssaa['rop_color_bytes_ratio']}x the ROP colour bytes. "
            f"The frame takes {msaa['frame_cycles_ratio']}x none's cycles with MSAA and {ssaa['frame_cycles_ratio']}x "
            f"with SSAA: this scene's frame is bound by the {by['none']['bottleneck']}, which MSAA barely loads more. "
            f"The samples do not fit the {l2_kb} KiB L2 beside everything else: with 4 samples the targets are "
            f"{storage} bytes against none's {W * H * 8}, so MSAA and SSAA move {msaa['dram_bytes']} and "
            f"{ssaa['dram_bytes']} DRAM bytes a frame where none's targets stay in the L2 ({by['none']['dram_bytes']} "
            "bytes). The resolve (glBlitFramebuffer) reads the 4 samples of each pixel and writes one: "
            f"{W * H * 4 * 4} bytes read and {W * H * 4} written a frame. ")
    text += ("MSAA fits deferred shading badly because the G-buffer must keep every sample, not the shaded colour: "
             f"msaa4-deferred writes {md_['color_writes_ratio']}x deferred's G-buffer and colour writes "
             f"({md_['rop_color_bytes_ratio']}x the ROP colour bytes; the G-buffer is 20 bytes a sample, "
             f"{W * H * 4 * 20} bytes at 4 samples a pixel here, {1920 * 1080 * 4 * 20 / 2**20:.0f} MiB at 1920x1080), "
             f"and its lighting pass reads and lights every sample: {md_['ps_lane_instructions_ratio']}x the shader lane "
             f"instructions, {md_['frame_cycles_ratio']}x the frame cycles, where forward MSAA costs "
             f"{msaa['frame_cycles_ratio']}x. (Lighting only the samples of edge pixels separately, as engines do, "
             "would recover most of it; this scene lights them all.) The frames are "
             f"{msaa['psnr_llvmpipe_db']} dB (MSAA), {ssaa['psnr_llvmpipe_db']} dB (SSAA) and "
             f"{md_['psnr_llvmpipe_db']} dB (MSAA deferred) from llvmpipe's; softpipe draws these captures without "
             "multisampling, so the stability test holds them to 40 dB of llvmpipe.")
    md += [text, ""]
    finish(os.path.join(args.out, "antialiasing.md"), md, failures, "antialiasing_study")


if __name__ == "__main__":
    main()
