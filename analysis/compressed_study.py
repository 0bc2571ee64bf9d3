#!/usr/bin/python3
"""Compressed textures study: one scene's texture stored as RGBA8, DXT1
(BC1, 8 bytes a 4x4 block) or DXT5 (BC3, 16 bytes a block), on the same
draw (traces/scenes/compressed-study-*, from
traces/scenes/compressed_textures.cpp: a plane in perspective at 512x384
with a 512x512 mipmapped texture across it, trilinear).

    /usr/bin/python3 analysis/compressed_study.py [--out docs/studies] [--gpusim build/gpusim]

Runs each capture's drawn frames (1-2; frame 0 is a clear) at the detailed
fidelity, under the default config and under config `mobile` (whose L2 holds
the DXT1 texture but neither of the others), and writes OUT/compressed-textures.csv,
.png and .md: per format, config and frame, the texels the texture units
read, the texture L1's hit rate, the bytes the texture L1s filled from the
L2, the texture bytes read from DRAM, the frame's core cycles and its
bottleneck, and PSNR against llvmpipe's frames.

First-principles checks (the script exits non-zero if one fails):
  the three formats read the same texels (one draw, one filter, one
  footprint); the texture memory is 4, 1 and 0.5 bytes a texel (RGBA8,
  DXT5, DXT1), and a line's texels nest (the texels of a 64-byte RGBA8 line,
  8x2 in the tiled layout, lie in one DXT5 line of 4 blocks, 16x4 texels,
  which lies in one DXT1 line of 8 blocks, 32x4), so the bytes the L1s fill
  from the L2 are ordered DXT1 <= DXT5 <= RGBA8, and for a footprint wider
  and taller than a line each compressed format fills at most half RGBA8's;
  the L1 hit rate does not fall; and a frame never reads more texture bytes
  from DRAM than its format's whole texture.
"""

import csv
import os

from study_common import ROOT, finish, psnr, run_gpusim, study_args

FORMATS = ["rgba8", "dxt1", "dxt5"]
BYTES_PER_TEXEL = {"rgba8": 4.0, "dxt1": 0.5, "dxt5": 1.0}
CONFIGS = ["default", "mobile"]
FRAMES = [1, 2]
W, H = 512, 384
TEXTURE_TEXELS = sum((512 >> k) ** 2 for k in range(10))  # the mip chain


def texture_stats(frame):
    t = frame["timing"]
    fmts = t.get("texture_formats", {})
    texels = sum(v["texels"] for v in fmts.values())
    lines = sum(v["lines_requested"] for v in fmts.values())
    misses = sum(v["l1_misses"] for v in fmts.values())
    return {
        "texels": texels,
        "l1_hit_rate": round(1 - misses / lines, 4) if lines else 0.0,
        "l2_bytes": sum(v["bytes_from_l2"] for v in fmts.values()),
        "dram_bytes": sum(v["bytes_from_dram"] for v in fmts.values()),
        "formats": "+".join(sorted(fmts)),
    }


def main():
    args = study_args(__doc__)
    rows, failures = [], []

    def check(cond, what):
        if not cond:
            failures.append(what)

    for cfg in CONFIGS:
        for fmt in FORMATS:
            trace = os.path.join(ROOT, "traces", "scenes", f"compressed-study-{fmt}.trace")
            run_dir = os.path.join(args.out, "runs", f"compressed-{fmt}-{cfg}")
            opts = ["--frames", "1-2", "--fidelity", "detailed"]
            if cfg != "default":
                opts += ["--config", cfg]
            r = run_gpusim(args.gpusim, trace, run_dir, *opts)
            ref = os.path.join(ROOT, "traces", "scenes", f"compressed-study-{fmt}", "llvmpipe")
            db = psnr(run_dir, ref, FRAMES)
            for fr in r["frames"]:
                if fr["index"] not in FRAMES:
                    continue
                row = {"format": fmt, "config": cfg, "frame": fr["index"], "l2_kb": r["config"]["l2.size_kb"]}
                row.update(texture_stats(fr))
                row["dram_total_bytes"] = sum(v if isinstance(v, (int, float)) else sum(v.values())
                                              for v in fr["timing"]["bandwidth"]["dram_bytes"].values())
                row["dram_color_bytes"] = sum(fr["timing"]["bandwidth"]["dram_bytes"].get("color", {}).values())
                row["frame_cycles"] = fr["timing"]["core_cycles"]
                row["bottleneck"] = fr["timing"]["bottleneck"]
                row["psnr_llvmpipe_db"] = db
                rows.append(row)

    key = {(r["format"], r["config"], r["frame"]): r for r in rows}
    for cfg in CONFIGS:
        for f in FRAMES:
            base = key[("rgba8", cfg, f)]
            check(key[("dxt1", cfg, f)]["l2_bytes"] <= key[("dxt5", cfg, f)]["l2_bytes"] <= base["l2_bytes"],
                  f"{cfg} frame {f}: L1 fill bytes not nested (DXT1 <= DXT5 <= RGBA8)")
            for fmt in FORMATS:
                r = key[(fmt, cfg, f)]
                for k in ("l2_bytes", "dram_bytes", "frame_cycles"):
                    r[k + "_ratio"] = round(r[k] / base[k], 3) if base[k] else ""
                check(r["texels"] == base["texels"],
                      f"{cfg} frame {f}: {fmt} reads {r['texels']} texels, RGBA8 {base['texels']}")
                if fmt != "rgba8":
                    check(r["l2_bytes"] <= base["l2_bytes"] * 0.5,
                          f"{cfg} frame {f}: {fmt} fills {r['l2_bytes']} bytes from the L2, over half RGBA8's "
                          f"{base['l2_bytes']}")
                check(r["l1_hit_rate"] >= base["l1_hit_rate"] - 0.005,
                      f"{cfg} frame {f}: {fmt}'s L1 hit rate {r['l1_hit_rate']} below RGBA8's {base['l1_hit_rate']}")
                whole = TEXTURE_TEXELS * BYTES_PER_TEXEL[fmt]
                check(r["dram_bytes"] <= whole * 1.05 + 4096,
                      f"{cfg} frame {f}: {fmt} reads {r['dram_bytes']} texture bytes from DRAM, more than its "
                      f"texture ({whole:.0f})")

    with open(os.path.join(args.out, "compressed-textures.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    metrics = [("l2_bytes", "L1 fill bytes (from L2)"), ("dram_bytes", "texture DRAM bytes"),
               ("frame_cycles", "frame cycles")]
    fig, axes = plt.subplots(1, len(CONFIGS), figsize=(11, 4), sharey=True)
    width = 0.8 / len(FORMATS)
    for ax, cfg in zip(axes, CONFIGS):
        for i, fmt in enumerate(FORMATS):
            vals = [sum(key[(fmt, cfg, f)][k + "_ratio"] or 0 for f in FRAMES) / len(FRAMES) for k, _ in metrics]
            ax.bar([j + i * width for j in range(len(metrics))], vals, width, label=fmt)
        ax.set_xticks([j + 0.4 - width / 2 for j in range(len(metrics))])
        ax.set_xticklabels([n for _, n in metrics], fontsize=8)
        ax.axhline(1.0, color="black", lw=0.8)
        ax.set_title(f"config {cfg} (L2 {key[('rgba8', cfg, 1)]['l2_kb']} KiB), against RGBA8", fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "compressed-textures.png"), dpi=100)

    md = ["# Compressed textures: DXT1 and DXT5 against RGBA8", "",
          "Regenerate: `/usr/bin/python3 analysis/compressed_study.py` (the captures are "
          "`traces/scenes/compressed-study-{rgba8,dxt1,dxt5}.trace`, from `traces/scenes/compressed_textures.cpp`: "
          f"a plane in perspective at {W}x{H} with one 512x512 texture and its mipmaps across the plane, "
          "filtered trilinear, stored as RGBA8 or compressed by the scene itself; OpenGL 4.5 core; frames "
          "1-2 at the detailed fidelity, under the default config and config `mobile`).", "",
          "| format | config | frame | texels | texture L1 hit rate | L1 fill bytes from L2 | texture DRAM bytes | "
          "all DRAM bytes | frame cycles | bottleneck | PSNR vs llvmpipe |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rat = lambda k: f" ({r[k + '_ratio']}x)" if r["format"] != "rgba8" and r[k + "_ratio"] != "" else ""
        md.append(f"| {r['format']} | {r['config']} | {r['frame']} | {r['texels']} | {r['l1_hit_rate']} | "
                  f"{r['l2_bytes']}{rat('l2_bytes')} | {r['dram_bytes']}{rat('dram_bytes')} | {r['dram_total_bytes']} | "
                  f"{r['frame_cycles']}{rat('frame_cycles')} | {r['bottleneck']} | {r['psnr_llvmpipe_db']} |")
    md += ["", "![compressed textures](compressed-textures.png)", ""]
    d = {k: key[k] for k in key}
    chain = {fmt: TEXTURE_TEXELS * BYTES_PER_TEXEL[fmt] for fmt in FORMATS}
    l2d = d[("rgba8", "default", 1)]["l2_kb"]
    l2s = d[("rgba8", "mobile", 1)]["l2_kb"]
    text = (
        "First principles: the texture units read the same texels whatever the format "
        f"({d[('rgba8', 'default', 1)]['texels']} a frame here: trilinear reads 8 a lookup), but what those texels "
        "cost in memory is the format's: RGBA8 stores 4 bytes a texel, DXT5 16 bytes a 4x4 block (1 byte a texel) and "
        "DXT1 8 bytes a block (half a byte). The caches hold and move the compressed blocks, as real texture caches "
        "do, and the texture unit decodes a block after the L1. So a 64-byte line holds 16 RGBA8 texels, 64 of DXT5 "
        "and 128 of DXT1, and the same footprint needs a quarter (DXT5) or an eighth (DXT1) of the lines. "
        f"Measured on the default config: the L1s fill {d[('dxt5', 'default', 1)]['l2_bytes_ratio']}x (DXT5) and "
        f"{d[('dxt1', 'default', 1)]['l2_bytes_ratio']}x (DXT1) RGBA8's bytes from the L2, and the L1 hit rate rises "
        f"from {d[('rgba8', 'default', 1)]['l1_hit_rate']} to {d[('dxt5', 'default', 1)]['l1_hit_rate']} and "
        f"{d[('dxt1', 'default', 1)]['l1_hit_rate']}. "
        f"The whole texture is {chain['rgba8'] / 1024:.0f} KiB as RGBA8, {chain['dxt5'] / 1024:.0f} KiB as DXT5 and "
        f"{chain['dxt1'] / 1024:.0f} KiB as DXT1; the frame reads level 0 in the plane's near half, and beside the "
        f"{W * H * 4 // 1024} KiB colour target its footprint does not stay in the {l2d} KiB L2 as RGBA8: the second "
        f"frame, with nothing new to upload, still reads {d[('rgba8', 'default', 2)]['dram_bytes']} texture bytes "
        f"from DRAM, against {d[('dxt5', 'default', 2)]['dram_bytes']} "
        f"({d[('dxt5', 'default', 2)]['dram_bytes_ratio']}x) for DXT5 and {d[('dxt1', 'default', 2)]['dram_bytes']} "
        f"({d[('dxt1', 'default', 2)]['dram_bytes_ratio']}x) for DXT1. On config mobile (a {l2s} KiB L2) the "
        f"figures are {d[('rgba8', 'mobile', 2)]['dram_bytes']}, {d[('dxt5', 'mobile', 2)]['dram_bytes']} and "
        f"{d[('dxt1', 'mobile', 2)]['dram_bytes']} bytes. "
        f"The second frame takes {d[('dxt5', 'default', 2)]['frame_cycles_ratio']}x (DXT5) and "
        f"{d[('dxt1', 'default', 2)]['frame_cycles_ratio']}x (DXT1) RGBA8's cycles on the default config, where "
        f"the frames are bound by the {d[('rgba8', 'default', 2)]['bottleneck']} (RGBA8) and the "
        f"{d[('dxt1', 'default', 2)]['bottleneck']} (DXT1), and {d[('dxt5', 'mobile', 2)]['frame_cycles_ratio']}x "
        f"and {d[('dxt1', 'mobile', 2)]['frame_cycles_ratio']}x on mobile, bound by the "
        f"{d[('rgba8', 'mobile', 2)]['bottleneck']} (RGBA8) and the {d[('dxt1', 'mobile', 2)]['bottleneck']} (DXT1): "
        f"there the texture is {d[('rgba8', 'mobile', 2)]['dram_bytes']} of the frame's "
        f"{d[('rgba8', 'mobile', 2)]['dram_total_bytes']} DRAM bytes as RGBA8 and "
        f"{d[('dxt1', 'mobile', 2)]['dram_bytes']} of {d[('dxt1', 'mobile', 2)]['dram_total_bytes']} as DXT1, and "
        f"the colour target's reads and writes {d[('rgba8', 'mobile', 2)]['dram_color_bytes']} and "
        f"{d[('dxt1', 'mobile', 2)]['dram_color_bytes']}, so the texture bytes saved buy fewer cycles. The bytes saved buy "
        "cycles only where memory is "
        "what "
        "the frame waits for. The decoder costs nothing in this model (a block is decoded at the L1's latency); a "
        "real GPU's decompressor sits in the same place. The frames are "
        f"{d[('rgba8', 'default', 1)]['psnr_llvmpipe_db']}, {d[('dxt5', 'default', 1)]['psnr_llvmpipe_db']} and "
        f"{d[('dxt1', 'default', 1)]['psnr_llvmpipe_db']} dB from llvmpipe's (RGBA8, DXT5, DXT1); the decoders "
        "themselves are bit-exact against llvmpipe on every format (traces/scenes/compressed-formats).")
    md += [text, ""]
    finish(os.path.join(args.out, "compressed-textures.md"), md, failures, "compressed_study")


if __name__ == "__main__":
    main()
