#!/usr/bin/python3
"""Shadow map study: where a shadow map acnes, what bias fixes, and what the
filters cost (traces/scenes/shadow-*, captured from
traces/scenes/shadow_maps.cpp).

    /usr/bin/python3 analysis/shadow_study.py [--out docs/studies] [--gpusim build/gpusim]

Three boxes on a ground plane under a low directional light; a 256x256
24-bit shadow map. Runs the five modes (no bias, slope-scaled bias, 3x3 PCF,
16-tap Poisson disk, PCSS) and writes OUT/shadow-maps.csv, .png and .md: per
mode, over frames 1-3, the shadow map's depth comparisons and the fraction
that passed, acne pixels (darker than the biased hard-shadow frame by more
than a tenth: self-shadowing the bias removes), texture lookups and texels,
texture-unit busy cycles and frame cycles.

First-principles checks (the script exits non-zero if one fails): a bilinear
shadow lookup compares four texels, so comparisons are 4 per lookup; an NxN
or N-tap filter makes N^2 or N lookups per shaded pixel (PCSS adds its 16
blocker reads), so comparisons grow as 1 : 9 : 16 from hard to PCF to
Poisson over the same pixels; without bias the lit ground fails about half
its comparisons against its own depth (the map stores the same surface, and
rounding decides), with bias almost none.
"""

import csv
import os

from study_common import ROOT, finish, run_gpusim, study_args

MODES = ["nobias", "bias", "pcf3", "poisson", "pcss"]


def run(gpusim, mode, out):
    d = os.path.join(out, "runs", f"shadow-{mode}")
    return d, run_gpusim(gpusim, os.path.join(ROOT, "traces", "scenes", f"shadow-{mode}.trace"), d, "--frames", "1-3")


def luma(png):
    import matplotlib.image as mpimg
    img = mpimg.imread(png)[:, :, :3]
    return img.mean(axis=2)


def main():
    args = study_args(__doc__)
    runs = {m: run(args.gpusim, m, args.out) for m in MODES}
    rows, failures = [], []
    for m in MODES:
        d, r = runs[m]
        frames = r["frames"][1:]
        tot = lambda k: sum(f["counters"].get(k, 0) for f in frames)
        compares, passes = tot("tex_shadow_compares"), tot("tex_shadow_passes")
        lookups = tot("tex_bilinear_lookups") + tot("tex_nearest_lookups")
        acne = 0
        for f in frames:
            i = f["index"]
            mine = luma(os.path.join(d, "frames", f"frame_{i:04d}.png"))
            ref = luma(os.path.join(runs["bias"][0], "frames", f"frame_{i:04d}.png"))
            acne += int(((ref - mine) > 0.1).sum())
        rows.append({"mode": m, "shadow_compares": compares, "pass_rate": round(passes / compares, 4) if compares else 0,
                     "compares_per_lookup": round(compares / tot("tex_bilinear_lookups"), 3) if tot("tex_bilinear_lookups") else 0,
                     "texture_lookups": lookups, "acne_pixels": acne,
                     "texture_busy": sum(f["timing"]["blocks"]["texture"]["busy"] for f in frames),
                     "frame_cycles": sum(f["timing"]["core_cycles"] for f in frames),
                     "ps_invocations": tot("ps_invocations")})
    by = {r["mode"]: r for r in rows}
    for r in rows:
        if r["mode"] != "pcss" and abs(r["compares_per_lookup"] - 4.0) > 1e-9:
            failures.append(f"{r['mode']}: {r['compares_per_lookup']} comparisons per bilinear shadow lookup, expected 4")
    # Same pixels shaded in every mode (the light pass is identical), so the
    # comparisons scale with the taps.
    for m, taps in [("pcf3", 9), ("poisson", 16)]:
        ratio = by[m]["shadow_compares"] / by["bias"]["shadow_compares"]
        if abs(ratio - taps) > 1e-6:
            failures.append(f"{m}: {ratio:.3f}x the hard-shadow comparisons, expected {taps}x")
    if not (0.3 < by["nobias"]["pass_rate"] < 0.7):
        failures.append(f"nobias passes {by['nobias']['pass_rate']} of its comparisons, expected about half")
    if by["bias"]["pass_rate"] < 0.85:
        failures.append(f"bias passes only {by['bias']['pass_rate']} of its comparisons")
    if by["nobias"]["acne_pixels"] <= 10 * max(1, by["pcf3"]["acne_pixels"]):
        failures.append("no bias should acne far more than the biased filters")
    with open(os.path.join(args.out, "shadow-maps.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(12, 5.2))
    for j, m in enumerate(MODES):
        ax = fig.add_subplot(2, 5, j + 1)
        ax.imshow(mpimg.imread(os.path.join(runs[m][0], "frames", "frame_0002.png")), interpolation="nearest")
        ax.set_title(m, fontsize=9)
        ax.axis("off")
    ax = fig.add_subplot(2, 3, 4)
    ax.bar(MODES, [by[m]["acne_pixels"] for m in MODES])
    ax.set_title("acne pixels (frames 1-3)", fontsize=9)
    ax.tick_params(labelsize=7)
    ax = fig.add_subplot(2, 3, 5)
    ax.bar(MODES, [by[m]["shadow_compares"] / by["bias"]["shadow_compares"] for m in MODES])
    ax.set_title("shadow comparisons, x hard shadows", fontsize=9)
    ax.tick_params(labelsize=7)
    ax = fig.add_subplot(2, 3, 6)
    ax.bar(MODES, [by[m]["frame_cycles"] / by["bias"]["frame_cycles"] for m in MODES])
    ax.set_title("frame cycles, x hard shadows", fontsize=9)
    ax.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "shadow-maps.png"), dpi=100)

    md = ["# Shadow maps: acne, bias and the cost of soft shadows", "",
          "Regenerate: `/usr/bin/python3 analysis/shadow_study.py` (the captures are `traces/scenes/shadow-MODE.trace`, "
          "from `traces/scenes/shadow_maps.cpp`, OpenGL 3.3 core at 160x120 with a 256x256 24-bit shadow map; frames 1-3, "
          "approximate fidelity, default config).", "",
          "| mode | shadow comparisons | passed | per lookup | acne pixels | texture busy cycles | frame cycles |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['mode']} | {r['shadow_compares']} | {100 * r['pass_rate']:.1f}% | {r['compares_per_lookup']} | "
                  f"{r['acne_pixels']} | {r['texture_busy']} | {r['frame_cycles']} |")
    md += ["", "![shadow maps](shadow-maps.png)", ""]
    md += [("First principles: every shadow lookup here is bilinear, so it compares four texels with the reference "
            "depth (4.0 per lookup); a 3x3 PCF takes 9 lookups and the Poisson filter 16 where hard shadows take one, "
            f"and the comparisons grow by exactly {by['pcf3']['shadow_compares'] / by['bias']['shadow_compares']:.0f}x and "
            f"{by['poisson']['shadow_compares'] / by['bias']['shadow_compares']:.0f}x over the same shaded pixels. "
            f"Without bias the lit ground compares its own depth with the map's copy of itself and passes only "
            f"{100 * by['nobias']['pass_rate']:.0f}% of the comparisons (rounding decides each; the acne is "
            f"{by['nobias']['acne_pixels']} pixels over three frames); the slope-scaled bias lifts that to "
            f"{100 * by['bias']['pass_rate']:.0f}%, and what fails then is real shadow. The wider kernels reach "
            "across the bias at this grazing light: Poisson's 2.5-texel radius brings some acne back "
            f"({by['poisson']['acne_pixels']} pixels) and PCSS, whose blocker search spans 6 texels and whose "
            f"filter widens to 8, more ({by['pcss']['acne_pixels']}). Softness costs texture work: the texture units are busy "
            f"{by['pcf3']['texture_busy'] / by['bias']['texture_busy']:.1f}x, "
            f"{by['poisson']['texture_busy'] / by['bias']['texture_busy']:.1f}x and "
            f"{by['pcss']['texture_busy'] / by['bias']['texture_busy']:.1f}x as long as for hard shadows, and the frames "
            f"take {by['pcf3']['frame_cycles'] / by['bias']['frame_cycles']:.2f}x, "
            f"{by['poisson']['frame_cycles'] / by['bias']['frame_cycles']:.2f}x and "
            f"{by['pcss']['frame_cycles'] / by['bias']['frame_cycles']:.2f}x the cycles."), ""]
    finish(os.path.join(args.out, "shadow-maps.md"), md, failures, "shadow_study")


if __name__ == "__main__":
    main()
