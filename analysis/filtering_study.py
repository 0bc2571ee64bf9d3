#!/usr/bin/python3
"""Texture filtering study: what nearest, bilinear and trilinear filtering
cost on the same receding ground plane (traces/scenes/texture-filtering-*,
captured from traces/scenes/texture_filtering.cpp).

    /usr/bin/python3 analysis/filtering_study.py [--out docs/studies] [--gpusim build/gpusim]

Runs each capture's drawn frames (1-3; frame 0 is a clear) under the default
config (512 KiB L2, which holds the 341 KiB mipmapped texture) and under
`mobile` (256 KiB L2, which does not), and writes OUT/texture-filtering.csv,
OUT/texture-filtering.png and OUT/texture-filtering.md: per filter, lookups,
texels, texels per lookup, L1 line requests, L1 hit rate, bytes from L2 and
from DRAM, texture-unit busy cycles and frame cycles, each also as a ratio to
bilinear.

First-principles checks (the script exits non-zero if one fails):
  texels per lookup: nearest 1, bilinear 4, trilinear 8 where minified and 4
  where magnified (GL uses the magnification filter there), so between 4 and 8;
  the texture unit's busy cycles follow texels / (texels per clock x units).
"""

import argparse
import csv
import os

from study_common import ROOT, finish, run_gpusim

MODES = ["nearest", "bilinear", "trilinear"]
CONFIGS = ["default", "mobile"]


def run(gpusim, mode, config, out):
    trace = os.path.join(ROOT, "traces", "scenes", f"texture-filtering-{mode}.trace")
    return run_gpusim(gpusim, trace, os.path.join(out, "runs", f"{mode}-{config}"), "--frames", "1-3", "--config",
                      config, "--fidelity", "detailed")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gpusim", default=os.path.join(ROOT, "build", "gpusim"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "studies"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows, failures = [], []
    for config in CONFIGS:
        for mode in MODES:
            r = run(args.gpusim, mode, config, args.out)
            tot = r["totals"]
            t = r["timing"]
            tex = t["texture"][mode]
            lookups = tot[f"tex_{mode}_lookups"]
            texels = tot[f"tex_{mode}_texels"]
            per = texels / lookups if lookups else 0
            lo, hi = {"nearest": (1, 1), "bilinear": (4, 4), "trilinear": (4, 8)}[mode]
            if not (lo <= per <= hi):
                failures.append(f"{config} {mode}: {per:.2f} texels per lookup, expected {lo}..{hi}")
            cfg = r["config"]
            rate = float(cfg["tex.texels_per_clock"]) * float(cfg["gpu.cores"])
            busy_units = t["blocks"]["texture"]["busy"] * t["blocks"]["texture"]["units"]
            # Each texture instruction costs ceil(texels / rate) cycles on its unit.
            if busy_units * float(cfg["tex.texels_per_clock"]) < texels:
                failures.append(f"{config} {mode}: texture units busy {busy_units} cycles for {texels} texels")
            rows.append({
                "config": config, "mode": mode, "lookups": lookups, "texels": texels, "texels_per_lookup": round(per, 3),
                "lines_requested": tex["lines_requested"],
                "l1_hit_rate": round(tex["l1_hits"] / tex["lines_requested"], 4) if tex["lines_requested"] else 0,
                "bytes_from_l2": tex["bytes_from_l2"], "bytes_from_dram": tex["bytes_from_dram"],
                "texture_busy_cycles": busy_units, "frame_cycles": sum(f["timing"]["core_cycles"] for f in r["frames"]),
                "texels_per_clock_all_units": rate,
            })
    for r in rows:
        b = next(x for x in rows if x["config"] == r["config"] and x["mode"] == "bilinear")
        for k in ["texels", "lines_requested", "bytes_from_l2", "bytes_from_dram", "texture_busy_cycles", "frame_cycles"]:
            r[k + "_vs_bilinear"] = round(r[k] / b[k], 3) if b[k] else ""
    with open(os.path.join(args.out, "texture-filtering.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    metrics = [("texels", "texels"), ("lines_requested", "L1 lines"), ("bytes_from_l2", "bytes L1<-L2"),
               ("bytes_from_dram", "bytes from DRAM"), ("texture_busy_cycles", "filter busy")]
    for ax, config in zip(axes, CONFIGS):
        sel = [r for r in rows if r["config"] == config]
        width = 0.8 / len(MODES)
        for i, r in enumerate(sel):
            ys = [r[k + "_vs_bilinear"] or 0 for k, _ in metrics]
            ax.bar([j + i * width for j in range(len(metrics))], ys, width, label=r["mode"])
        ax.set_xticks([j + width for j in range(len(metrics))])
        ax.set_xticklabels([n for _, n in metrics], rotation=20, fontsize=8)
        ax.axhline(1.0, color="black", lw=0.8)
        ax.set_title(f"config {config}: ratio to bilinear")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "texture-filtering.png"), dpi=100)

    md = ["# Texture filtering: what each filter costs", "",
          "Regenerate: `/usr/bin/python3 analysis/filtering_study.py` (the captures are "
          "`traces/scenes/texture-filtering-{nearest,bilinear,trilinear}.trace`, from "
          "`traces/scenes/texture_filtering.cpp`: a receding ground plane with a 256x256 mipmapped texture at 160x120; "
          "frames 1-3, detailed fidelity).", "",
          "| config | filter | lookups | texels | texels/lookup | L1 lines | L1 hit rate | bytes L1<-L2 | bytes from DRAM | filter busy cycles | frame cycles |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rat = lambda k: f" ({r[k + '_vs_bilinear']}x)" if r[k + "_vs_bilinear"] != "" else ""
        md.append(f"| {r['config']} | {r['mode']} | {r['lookups']} | {r['texels']}{rat('texels')} | {r['texels_per_lookup']} | "
                  f"{r['lines_requested']}{rat('lines_requested')} | {100 * r['l1_hit_rate']:.1f}% | "
                  f"{r['bytes_from_l2']}{rat('bytes_from_l2')} | {r['bytes_from_dram']}{rat('bytes_from_dram')} | "
                  f"{r['texture_busy_cycles']}{rat('texture_busy_cycles')} | {r['frame_cycles']}{rat('frame_cycles')} |")
    md += ["", "![ratios to bilinear](texture-filtering.png)", ""]
    tri = {c: next(r for r in rows if r["config"] == c and r["mode"] == "trilinear") for c in CONFIGS}
    bil = {c: next(r for r in rows if r["config"] == c and r["mode"] == "bilinear") for c in CONFIGS}
    d = tri["default"]
    text = ("First principles: a nearest lookup reads 1 texel, a bilinear one 4, a trilinear one 8 where the "
            "footprint is minified (two mip levels) and 4 where it is magnified (GL uses the magnification filter); "
            f"trilinear's {d['texels_per_lookup']} texels per lookup puts {100 * (d['texels_per_lookup'] - 4) / 4:.0f}% "
            "of this plane's lookups in the minified range. The seed says trilinear runs at half the bilinear rate "
            "and \"may require up to 5 times the bandwidth\". Here the filter pipeline is busy "
            f"{d['texture_busy_cycles_vs_bilinear']}x as long (its rate is texels per clock, so half rate where "
            f"minified), the L1 is asked for {d['lines_requested_vs_bilinear']}x the lines, and the L2 serves "
            f"{d['bytes_from_l2_vs_bilinear']}x the bytes under the default config ({tri['mobile']['bytes_from_l2_vs_bilinear']}x "
            f"under `mobile`): the L1 hits more often on trilinear's extra lines ({100 * d['l1_hit_rate']:.0f}% against "
            f"{100 * bil['default']['l1_hit_rate']:.0f}%), so the bandwidth behind it grows less than the texels do, "
            "well short of 5x on this scene. ")
    if all(r["bytes_from_dram"] == 0 for r in rows):
        text += ("DRAM sees no texture bytes in frames 1-3 under either config: the texels the plane touches stay in "
                 "the L2 after frame 0 fetched them, so this scene says nothing about DRAM bandwidth per filter; a "
                 "scene with a larger texture or a smaller L2 would.")
    else:
        text += f"DRAM: trilinear reads {d['bytes_from_dram_vs_bilinear'] or 'n/a'}x bilinear's texture bytes."
    md += [text, ""]
    finish(os.path.join(args.out, "texture-filtering.md"), md, failures, "filtering_study")


if __name__ == "__main__":
    main()
