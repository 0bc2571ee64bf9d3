#!/usr/bin/python3
"""Bandwidth and throughput report, as Markdown with PNG charts, for one run
or for one sweep.

    /usr/bin/python3 analysis/bandwidth_report.py out/terrain          # a gpusim run folder
    /usr/bin/python3 analysis/bandwidth_report.py sweep-out            # a gpusim sweep folder
    ... [--out DIR] [--top 10]

For a run (report.json) it writes into DIR (default: the run folder):
  bandwidth.md              the report
  bw_bytes.png              bytes per client at each level (L1, L2, DRAM read, DRAM write)
  bw_achieved.png           achieved DRAM bandwidth per frame against the peak
  bw_utilisation.png        per-block utilisation over the run
and the tables: bytes per client and level, achieved against peak per frame,
utilisation and stalls per block, the bottleneck of every draw, and the top
draws by cycles.

For a sweep (results.csv) it writes sweep_bandwidth.md and bw_sweep.png:
achieved against peak DRAM bandwidth and bytes per client for every job.

Every figure is read from the reports; nothing is modelled here.
"""

import argparse
import csv
import json
import os
import sys

CLIENTS = ["command", "vertex", "index", "texture", "uniform", "color", "depth", "other"]


def fmt_bytes(n):
    n = float(n)
    for unit in ["B", "KiB", "MiB", "GiB"]:
        if abs(n) < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024


def run_report(folder, out, top, plt):
    with open(os.path.join(folder, "report.json")) as f:
        r = json.load(f)
    if r.get("timing") is None:
        sys.exit(f"bandwidth_report: {folder}/report.json has no timing (run at a timing fidelity)")
    t = r["timing"]
    bw = t["bandwidth"]
    md = [f"# Bandwidth and throughput: `{r['trace']}`", "",
          f"Fidelity `{r['fidelity']}`, {len(r['frames'])} frames, {t['core_cycles']} core cycles "
          f"({t['time_ns'] / 1000:.1f} us), bottleneck **{t['bottleneck']}**. "
          f"Config: {r['config'].get('gpu.cores')} cores at {r['config'].get('gpu.core_clock_mhz')} MHz, "
          f"L2 {r['config'].get('l2.size_kb')} KiB, DRAM `{r['config'].get('dram.preset')}`.", ""]

    # Bytes per client and level.
    levels = [("L1", {c: bw["l1_bytes"].get(c, 0) for c in CLIENTS}), ("L2", {c: bw["l2_bytes"].get(c, 0) for c in CLIENTS}),
              ("DRAM read", {c: bw["dram_bytes"].get(c, {}).get("read", 0) for c in CLIENTS}),
              ("DRAM write", {c: bw["dram_bytes"].get(c, {}).get("write", 0) for c in CLIENTS})]
    used = [c for c in CLIENTS if any(lv[c] for _, lv in levels)]
    md += ["## Bytes per client and level", "", "| client | " + " | ".join(n for n, _ in levels) + " |",
           "|---" * (len(levels) + 1) + "|"]
    for c in used:
        md.append(f"| {c} | " + " | ".join(fmt_bytes(lv[c]) for _, lv in levels) + " |")
    md.append("| **total** | " + " | ".join(fmt_bytes(sum(lv.values())) for _, lv in levels) + " |")
    md += ["", "Hit rates: " + ", ".join(f"{k} {100 * v:.1f}%" for k, v in bw["hit_rates"].items()) + ".", ""]
    fig, ax = plt.subplots(figsize=(7, 4))
    bottom = [0.0] * len(levels)
    for c in used:
        ys = [lv[c] / 2**20 for _, lv in levels]
        ax.bar([n for n, _ in levels], ys, bottom=bottom, label=c)
        bottom = [b + y for b, y in zip(bottom, ys)]
    ax.set_ylabel("MiB")
    ax.set_title("bytes per client and level")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "bw_bytes.png"), dpi=100)
    plt.close(fig)
    md += ["![bytes](bw_bytes.png)", ""]

    # Achieved against peak, per frame.
    frames = [f for f in r["frames"] if f.get("timing")]
    peak = bw["dram_peak_gbps"]
    md += ["## DRAM bandwidth: achieved against peak", "",
           f"Whole run: {bw['dram_achieved_gbps']:.2f} of {peak:.1f} GB/s ({100 * bw['dram_achieved_gbps'] / peak:.1f}%); "
           f"row hits {bw['dram_row_hits']}, misses {bw['dram_row_misses']}, conflicts {bw['dram_row_conflicts']}, "
           f"refreshes {bw['dram_refreshes']}.", "",
           "| frame | level | core cycles | DRAM bytes | GB/s | of peak | bottleneck |", "|---|---|---|---|---|---|---|"]
    for f in frames:
        ft = f["timing"]
        b = sum(v.get("read", 0) + v.get("write", 0) for v in ft["bandwidth"]["dram_bytes"].values())
        g = ft["bandwidth"]["dram_achieved_gbps"]
        md.append(f"| {f['index']} | {f['level']} | {ft['core_cycles']} | {fmt_bytes(b)} | {g:.2f} | {100 * g / peak:.1f}% | {ft['bottleneck']} |")
    md.append("")
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.bar([str(f["index"]) for f in frames], [f["timing"]["bandwidth"]["dram_achieved_gbps"] for f in frames], label="achieved")
    ax.axhline(peak, color="red", ls="--", label=f"peak {peak:.1f} GB/s")
    ax.set_xlabel("frame")
    ax.set_ylabel("GB/s")
    ax.set_yscale("log")
    ax.set_title("DRAM bandwidth per frame")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "bw_achieved.png"), dpi=100)
    plt.close(fig)
    md += ["![achieved](bw_achieved.png)", ""]

    # Utilisation per block.
    blocks = t["blocks"]
    md += ["## Utilisation per block", "", "| block | units | busy | utilisation | stalls |", "|---|---|---|---|---|"]
    for name, b in blocks.items():
        st = ", ".join(f"{k} {v}" for k, v in b["stall"].items() if v) or "-"
        md.append(f"| {name} | {b['units']} | {b['busy']} | {100 * b['utilisation']:.1f}% | {st} |")
    md.append("")
    fig, ax = plt.subplots(figsize=(7, 3.5))
    names = list(blocks.keys())
    ax.barh(names, [100 * blocks[n]["utilisation"] for n in names])
    ax.set_xlabel("utilisation (%)")
    ax.set_title("per-block utilisation over the run")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "bw_utilisation.png"), dpi=100)
    plt.close(fig)
    md += ["![utilisation](bw_utilisation.png)", ""]

    # The bottleneck of every draw, and the top draws by cycles.
    draws = []
    for f in r["frames"]:
        for i, d in enumerate(f["draws"]):
            if d.get("timing"):
                dt = d["timing"]
                u = sorted(((b["utilisation"], n) for n, b in dt["blocks"].items()
                            if n not in ("l2", "texture_l1", "vertex_l1", "color_cache", "depth_cache")), reverse=True)
                dram = sum(v.get("read", 0) + v.get("write", 0) for v in dt["bandwidth"]["dram_bytes"].values())
                draws.append((f["index"], i, d, dt["core_cycles"], dt["bottleneck"], u[:3], dram))
    counts = {}
    for x in draws:
        counts[x[4]] = counts.get(x[4], 0) + 1
    md += ["## The bottleneck per draw", "",
           "Draws by their bottleneck block: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1])) + ".",
           "", "| frame | draw | call | program | mode | count | core cycles | bottleneck | top utilisation | DRAM bytes |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for fr, i, d, cyc, bn, u, dram in draws[:200]:
        md.append(f"| {fr} | {i} | {d['call']} | {d['program']} | {d['mode']} | {d['count']} | {cyc} | {bn} | "
                  + ", ".join(f"{n} {100 * x:.0f}%" for x, n in u) + f" | {fmt_bytes(dram)} |")
    if len(draws) > 200:
        md.append(f"| ... | {len(draws) - 200} more | | | | | | | | |")
    total = sum(x[3] for x in draws) or 1
    md += ["", f"## The top {top} draws by cycles", "", "| rank | frame | draw | call | program | core cycles | share | bottleneck |",
           "|---|---|---|---|---|---|---|---|"]
    for k, (fr, i, d, cyc, bn, u, dram) in enumerate(sorted(draws, key=lambda x: -x[3])[:top]):
        md.append(f"| {k + 1} | {fr} | {i} | {d['call']} | {d['program']} | {cyc} | {100 * cyc / total:.1f}% | {bn} |")
    with open(os.path.join(out, "bandwidth.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print(f"bandwidth_report: wrote {out}/bandwidth.md and 3 charts")


def sweep_report(folder, out, plt):
    with open(os.path.join(folder, "results.csv")) as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok" and r.get("dram_gbps")]
    if not rows:
        sys.exit(f"bandwidth_report: no finished timed jobs in {folder}/results.csv")
    cols = list(rows[0].keys())
    params = cols[cols.index("trace") + 1:cols.index("key")]
    label = lambda r: r["trace"] + " " + "/".join(r[p] for p in params)
    md = [f"# Bandwidth across a sweep: `{folder}`", "",
          "| trace | " + " | ".join(params) + " | DRAM GB/s | peak | of peak | DRAM bytes | texture DRAM read | colour DRAM write | bottleneck |",
          "|---" * (len(params) + 8) + "|"]
    for r in rows:
        md.append(f"| {r['trace']} | " + " | ".join(r[p] for p in params) +
                  f" | {float(r['dram_gbps']):.2f} | {float(r['dram_peak_gbps']):.1f} | {100 * float(r['dram_fraction_of_peak']):.1f}% | "
                  f"{fmt_bytes(r['dram_bytes'])} | {fmt_bytes(r.get('bytes.dram_read.texture') or 0)} | "
                  f"{fmt_bytes(r.get('bytes.dram_write.color') or 0)} | {r['bottleneck']} |")
    fig, ax = plt.subplots(figsize=(9, 4.5))
    xs = range(len(rows))
    ax.bar(xs, [float(r["dram_gbps"]) for r in rows], label="achieved")
    ax.plot(xs, [float(r["dram_peak_gbps"]) for r in rows], "r_", markersize=12, label="peak")
    ax.set_xticks(list(xs))
    ax.set_xticklabels([label(r) for r in rows], rotation=90, fontsize=5)
    ax.set_ylabel("GB/s")
    ax.set_yscale("log")
    ax.set_title("DRAM bandwidth per job: achieved against peak")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "bw_sweep.png"), dpi=100)
    plt.close(fig)
    md += ["", "![sweep bandwidth](bw_sweep.png)", ""]
    with open(os.path.join(out, "sweep_bandwidth.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print(f"bandwidth_report: wrote {out}/sweep_bandwidth.md and bw_sweep.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", help="a gpusim run folder (report.json) or sweep folder (results.csv)")
    ap.add_argument("--out", help="output folder (default: the input folder)")
    ap.add_argument("--top", type=int, default=10, help="how many of the costliest draws to list")
    args = ap.parse_args()
    out = args.out or args.folder
    os.makedirs(out, exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if os.path.exists(os.path.join(args.folder, "report.json")):
        run_report(args.folder, out, args.top, plt)
    elif os.path.exists(os.path.join(args.folder, "results.csv")):
        sweep_report(args.folder, out, plt)
    else:
        sys.exit(f"bandwidth_report: {args.folder} has neither report.json (a run) nor results.csv (a sweep)")


if __name__ == "__main__":
    main()
