#!/usr/bin/python3
"""Texture filtering study: what nearest, bilinear, trilinear and 2x-16x
anisotropic filtering cost on the same receding ground plane
(traces/scenes/texture-filtering-*, captured from
traces/scenes/texture_filtering.cpp).

    /usr/bin/python3 analysis/filtering_study.py [--out docs/studies] [--gpusim build/gpusim]

Runs each capture's drawn frames (1-3; frame 0 is a clear) under the default
config (512 KiB L2, which holds the 341 KiB mipmapped texture) and under
`mobile` (256 KiB L2, which does not), and writes OUT/texture-filtering.csv,
OUT/texture-filtering.png and OUT/texture-filtering.md: per filter, lookups,
texels, texels per lookup, L1 line requests, L1 hit rate, bytes from L2 and
from DRAM, texture-unit busy cycles and frame cycles, each also as a ratio to
bilinear, and each run's PSNR against Mesa's frames. Anisotropic filtering
runs twice: with the EWA filter Mesa uses (tex.aniso_filter=ewa, the default)
and with N trilinear probes along the major axis (tex.aniso_filter=probes,
how GPUs approximate it).

First-principles checks (the script exits non-zero if one fails):
  texels per lookup: nearest 1, bilinear 4, trilinear 8 where minified and 4
  where magnified (GL uses the magnification filter there), so between 4 and 8;
  N probes: between 4 and 8N; EWA: the texels inside an ellipse whose minor
  radius at the chosen level is sqrt(r^2 + 1) with r in [1, 2) (the level is
  floor(log2) of the minor axis; 0 <= r < 1 where magnified) and whose major
  radius is at most sqrt((N r)^2 + 1), so between 2 (a unit circle, less its
  rim) and 1.25 pi sqrt(5) sqrt(4 N^2 + 1);
  the texture unit's busy cycles follow texels / (texels per clock x units).
"""

import csv
import math
import os

from study_common import ROOT, finish, psnr, run_gpusim, study_args

# (name, capture, extra options): the anisotropic captures run under both filters.
MODES = [("nearest", "nearest", []), ("bilinear", "bilinear", []), ("trilinear", "trilinear", [])]
MODES += [(f"aniso{n}", f"aniso{n}", []) for n in (2, 4, 8, 16)]
MODES += [(f"aniso{n}-probes", f"aniso{n}", ["--set", "tex.aniso_filter=probes"]) for n in (2, 4, 8, 16)]
CONFIGS = ["default", "mobile"]
FRAMES = [1, 2, 3]


def run(gpusim, name, capture, extra, config, out):
    trace = os.path.join(ROOT, "traces", "scenes", f"texture-filtering-{capture}.trace")
    return run_gpusim(gpusim, trace, os.path.join(out, "runs", f"{name}-{config}"), "--frames", "1-3", "--config",
                      config, "--fidelity", "detailed", *extra)


def reference(capture, renderer):
    return os.path.join(ROOT, "traces", "scenes", f"texture-filtering-{capture}", renderer)


def main():
    args = study_args(__doc__)
    rows, failures = [], []
    for config in CONFIGS:
        for name, capture, extra in MODES:
            r = run(args.gpusim, name, capture, extra, config, args.out)
            tot = r["totals"]
            t = r["timing"]
            kind = "anisotropic" if name.startswith("aniso") else name
            tex = t["texture"][kind]
            lookups = tot[f"tex_{kind}_lookups"]
            texels = tot[f"tex_{kind}_texels"]
            per = texels / lookups if lookups else 0
            if name.startswith("aniso"):
                n = int(capture[5:])
                lo, hi = (4, 8 * n) if extra else (2, 1.25 * math.pi * math.sqrt(5) * math.sqrt(4 * n * n + 1))
            else:
                lo, hi = {"nearest": (1, 1), "bilinear": (4, 4), "trilinear": (4, 8)}[name]
            if not (lo <= per <= hi):
                failures.append(f"{config} {name}: {per:.2f} texels per lookup, expected {lo}..{hi:.1f}")
            cfg = r["config"]
            rate = float(cfg["tex.texels_per_clock"]) * float(cfg["gpu.cores"])
            busy_units = t["blocks"]["texture"]["busy"] * t["blocks"]["texture"]["units"]
            # Each texture instruction costs ceil(texels / rate) cycles on its unit.
            if busy_units * float(cfg["tex.texels_per_clock"]) < texels:
                failures.append(f"{config} {mode}: texture units busy {busy_units} cycles for {texels} texels")
            run_dir = os.path.join(args.out, "runs", f"{name}-{config}")
            rows.append({
                "config": config, "mode": name, "lookups": lookups, "texels": texels, "texels_per_lookup": round(per, 3),
                "lines_requested": tex["lines_requested"],
                "l1_hit_rate": round(tex["l1_hits"] / tex["lines_requested"], 4) if tex["lines_requested"] else 0,
                "bytes_from_l2": tex["bytes_from_l2"], "bytes_from_dram": tex["bytes_from_dram"],
                "texture_busy_cycles": busy_units, "frame_cycles": sum(f["timing"]["core_cycles"] for f in r["frames"]),
                "texels_per_clock_all_units": rate,
                "psnr_llvmpipe_db": psnr(run_dir, reference(capture, "llvmpipe"), FRAMES),
                "psnr_softpipe_db": psnr(run_dir, reference(capture, "softpipe"), FRAMES),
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
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5), sharey=True)
    metrics = [("texels", "texels"), ("lines_requested", "L1 lines"), ("bytes_from_l2", "bytes L1<-L2"),
               ("bytes_from_dram", "bytes from DRAM"), ("texture_busy_cycles", "filter busy")]
    for ax, config in zip(axes, CONFIGS):
        sel = [r for r in rows if r["config"] == config]
        width = 0.9 / len(MODES)
        for i, r in enumerate(sel):
            ys = [r[k + "_vs_bilinear"] or 0 for k, _ in metrics]
            ax.bar([j + i * width for j in range(len(metrics))], ys, width, label=r["mode"])
        ax.set_xticks([j + 0.45 for j in range(len(metrics))])
        ax.set_xticklabels([n for _, n in metrics], rotation=20, fontsize=8)
        ax.set_yscale("log")
        ax.axhline(1.0, color="black", lw=0.8)
        ax.set_title(f"config {config}: ratio to bilinear (log scale)")
        ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "texture-filtering.png"), dpi=100)

    md = ["# Texture filtering: what each filter costs", "",
          "Regenerate: `/usr/bin/python3 analysis/filtering_study.py` (the captures are "
          "`traces/scenes/texture-filtering-{nearest,bilinear,trilinear,aniso2,aniso4,aniso8,aniso16}.trace`, from "
          "`traces/scenes/texture_filtering.cpp`: a receding ground plane with a 256x256 mipmapped texture at 160x120; "
          "frames 1-3, detailed fidelity). `anisoN` is Mesa's filter, an elliptical weighted average (EWA) over the "
          "footprint (`tex.aniso_filter=ewa`, the default); `anisoN-probes` is the same capture with N trilinear "
          "probes along the footprint's major axis (`--set tex.aniso_filter=probes`), as GPUs approximate it. PSNR is "
          "the mean over frames 1-3 against each Mesa renderer.", "",
          "| config | filter | lookups | texels | texels/lookup | L1 lines | L1 hit rate | bytes L1<-L2 | bytes from DRAM | filter busy cycles | frame cycles | PSNR llvmpipe | PSNR softpipe |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rat = lambda k: f" ({r[k + '_vs_bilinear']}x)" if r[k + "_vs_bilinear"] != "" else ""
        md.append(f"| {r['config']} | {r['mode']} | {r['lookups']} | {r['texels']}{rat('texels')} | {r['texels_per_lookup']} | "
                  f"{r['lines_requested']}{rat('lines_requested')} | {100 * r['l1_hit_rate']:.1f}% | "
                  f"{r['bytes_from_l2']}{rat('bytes_from_l2')} | {r['bytes_from_dram']}{rat('bytes_from_dram')} | "
                  f"{r['texture_busy_cycles']}{rat('texture_busy_cycles')} | {r['frame_cycles']}{rat('frame_cycles')} | "
                  f"{r['psnr_llvmpipe_db']} | {r['psnr_softpipe_db']} |")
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
    if all(r["bytes_from_dram"] == 0 for r in rows if r["mode"] in ("nearest", "bilinear", "trilinear")):
        text += ("DRAM sees no texture bytes for these three filters in frames 1-3 under either config: the texels "
                 "the plane touches stay in the L2 after frame 0 fetched them.")
    else:
        text += f"DRAM: trilinear reads {d['bytes_from_dram_vs_bilinear'] or 'n/a'}x bilinear's texture bytes."
    md += [text, ""]
    pick = lambda m: next(r for r in rows if r["config"] == "default" and r["mode"] == m)
    e2, e16, p2, p16 = pick("aniso2"), pick("aniso16"), pick("aniso2-probes"), pick("aniso16-probes")
    mob16 = next(r for r in rows if r["config"] == "mobile" and r["mode"] == "aniso16")
    md += [("Anisotropic filtering: Mesa's EWA reads every texel inside the footprint's ellipse at the level of its "
            f"minor axis, {e2['texels_per_lookup']} texels a lookup at 2x and {e16['texels_per_lookup']} at 16x "
            f"({e16['texels_vs_bilinear']}x bilinear's texels, {e16['lines_requested_vs_bilinear']}x its L1 lines, "
            f"{e16['bytes_from_l2_vs_bilinear']}x its L2 bytes; the filter pipeline is busy "
            f"{e16['texture_busy_cycles_vs_bilinear']}x as long and the frame takes {e16['frame_cycles_vs_bilinear']}x "
            "the cycles). The finer levels it reads do not fit the texture L1s (their hit rate falls from "
            f"{100 * bil['default']['l1_hit_rate']:.0f}% to {100 * e16['l1_hit_rate']:.0f}%), and under `mobile`'s "
            f"smaller L2 they reach DRAM ({mob16['bytes_from_dram']} bytes in three frames at 16x, where the "
            "isotropic filters read none). The probe approximation takes up to N trilinear probes, 8 texels each "
            f"where minified: {p2['texels_per_lookup']} texels a lookup at 2x and {p16['texels_per_lookup']} at 16x "
            f"(about {p16['texels_per_lookup'] / 8:.1f} probes), more than EWA reads, since EWA's ellipse at the minor "
            "axis' level holds fewer texels than N whole trilinear footprints along it. It is also further from the "
            f"reference: at 16x the probes' frames are {p16['psnr_softpipe_db']} dB from softpipe where EWA's are "
            f"{e16['psnr_softpipe_db']} dB. llvmpipe renders every anisotropic capture alike (its frames for 2x and "
            "16x are identical, so it does not apply the maximum anisotropy as softpipe does), so against llvmpipe EWA at 2x "
            f"is {e2['psnr_llvmpipe_db']} dB, inside the envelope the frame tests allow."), ""]
    finish(os.path.join(args.out, "texture-filtering.md"), md, failures, "filtering_study")


if __name__ == "__main__":
    main()
