#!/usr/bin/python3
"""Charts and a Markdown summary from a `gpusim sweep` results folder.

    ./build/gpusim sweep analysis/sweeps/architecture.yaml -o sweep-out
    /usr/bin/python3 analysis/sweep_report.py sweep-out [--metric frame_time_us]
                     [--baseline gpu.cores=4,dram.preset=gddr6-14000,tex.l1.size_kb=16]

Reads OUT/results.csv and writes into OUT (or --out):
  sweep_<param>.png    the metric against each grid parameter, one line per
                       trace, the other parameters at the baseline's values
  sweep_speedup.png    each point's speed-up in frame time over the baseline,
                       per trace, points ordered by their cost proxy
  sweep_pareto.png     geometric-mean frame time over the traces against a cost
                       proxy (cores x GHz, and cache KiB as the point size),
                       the Pareto front marked
  sweep_report.md      the tables behind the charts: the bottleneck of each
                       trace at the baseline, how frame time scales with each
                       parameter, and the Pareto-optimal points

The baseline is by default the middle value of every parameter.
Every figure comes from the jobs' reports; nothing is modelled here.
"""

import argparse
import csv
import math
import os
import sys

NUMERIC_META = {"trace", "key", "status", "error", "bottleneck"}


def load(path):
    with open(os.path.join(path, "results.csv")) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"sweep_report: {path}/results.csv has no rows")
    return rows


def grid_params(rows):
    """The grid's parameters: the columns between 'trace' and 'key'."""
    cols = list(rows[0].keys())
    return cols[cols.index("trace") + 1:cols.index("key")]


def as_number(v):
    try:
        return float(v)
    except ValueError:
        return None


def ordered_values(rows, p):
    vals = []
    for r in rows:
        if r[p] not in vals:
            vals.append(r[p])
    nums = [as_number(v) for v in vals]
    if all(n is not None for n in nums):
        vals = [v for _, v in sorted(zip(nums, vals))]
    return vals


def geomean(xs):
    xs = [x for x in xs if x > 0]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", help="a gpusim sweep output folder (with results.csv)")
    ap.add_argument("--out", help="where the charts and sweep_report.md go (default: the results folder)")
    ap.add_argument("--metric", default="frame_time_us", help="a results.csv column (default frame_time_us)")
    ap.add_argument("--baseline", help="param=value,... (default: the middle value of each parameter)")
    args = ap.parse_args()
    out = args.out or args.results
    os.makedirs(out, exist_ok=True)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = load(args.results)
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    params = grid_params(rows)
    values = {p: ordered_values(rows, p) for p in params}
    base = {p: v[len(v) // 2] for p, v in values.items()}
    if args.baseline:
        for kv in args.baseline.split(","):
            k, v = kv.split("=", 1)
            if k not in base:
                sys.exit(f"sweep_report: --baseline names {k}, which is not a grid parameter ({', '.join(params)})")
            base[k] = v
    traces = []
    for r in ok:
        if r["trace"] not in traces:
            traces.append(r["trace"])
    m = args.metric
    if ok and m not in ok[0]:
        sys.exit(f"sweep_report: no column {m} in results.csv")

    def at(trace, point):
        for r in ok:
            if r["trace"] == trace and all(r[p] == v for p, v in point.items()):
                return r
        return None

    md = [f"# Sweep report: {args.results}", "",
          f"{len(rows)} jobs ({len(ok)} ok, {len(failed)} failed or not run), {len(traces)} traces, "
          f"parameters: " + ", ".join(f"`{p}` {values[p]}" for p in params) + ".", "",
          "Baseline: " + ", ".join(f"`{p}={v}`" for p, v in base.items()) + f". Metric: `{m}`.", ""]

    # Bottleneck and utilisation at the baseline.
    md += ["## The baseline", "", "| trace | " + m + " | bottleneck | shader | texture | rop | dram | DRAM GB/s of peak |",
           "|---|---|---|---|---|---|---|---|"]
    for t in traces:
        r = at(t, base)
        if not r:
            continue
        u = lambda b: f"{100 * float(r.get('util.' + b) or 0):.0f}%"
        md.append(f"| {t} | {float(r[m]):.1f} | {r['bottleneck']} | {u('shader')} | {u('texture')} | {u('rop')} | {u('dram')} | "
                  f"{float(r['dram_gbps']):.1f} of {float(r['dram_peak_gbps']):.1f} |")
    md.append("")

    # The metric against each parameter, the others at the baseline.
    md += ["## Scaling", "", "The metric at each value of one parameter, the others at the baseline, "
           "as a ratio to the parameter's first value.", ""]
    for p in params:
        fig, ax = plt.subplots(figsize=(6, 4))
        xs = values[p]
        md += [f"### `{p}`", "", "| trace | " + " | ".join(xs) + " |", "|---" * (len(xs) + 1) + "|"]
        for t in traces:
            ys = []
            for v in xs:
                r = at(t, dict(base, **{p: v}))
                ys.append(float(r[m]) if r else float("nan"))
            ax.plot(range(len(xs)), ys, marker="o", label=t)
            md.append(f"| {t} | " + " | ".join(f"{y:.1f} ({y / ys[0]:.2f}x)" if ys[0] else f"{y:.1f}" for y in ys) + " |")
        md.append("")
        ax.set_xticks(range(len(xs)))
        ax.set_xticklabels(xs)
        ax.set_xlabel(p)
        ax.set_ylabel(m)
        ax.set_yscale("log")
        ax.set_title(f"{m} against {p}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"sweep_{p.replace('.', '_')}.png"), dpi=100)
        plt.close(fig)
        md += [f"![{p}](sweep_{p.replace('.', '_')}.png)", ""]

    # Speed-up over the baseline, points ordered by cost.
    def cost(r):
        return float(r["cfg.cores"]) * float(r["cfg.core_clock_mhz"]) / 1000.0

    points = []
    for r in ok:
        pt = tuple(r[p] for p in params)
        if pt not in points:
            points.append(pt)
    first = {pt: next(r for r in ok if tuple(r[p] for p in params) == pt) for pt in points}
    points.sort(key=lambda pt: (cost(first[pt]), float(first[pt]["cfg.cache_kb"]), pt))
    fig, ax = plt.subplots(figsize=(9, 4))
    for t in traces:
        b = at(t, base)
        if not b:
            continue
        ys = []
        for pt in points:
            r = at(t, dict(zip(params, pt)))
            ys.append(float(b[m]) / float(r[m]) if r and float(r[m]) else float("nan"))
        ax.plot(range(len(points)), ys, marker=".", label=t)
    ax.axhline(1.0, color="black", lw=0.8)
    ax.set_xticks(range(len(points)))
    ax.set_xticklabels(["/".join(pt) for pt in points], rotation=90, fontsize=6)
    ax.set_ylabel(f"speed-up over the baseline ({m})")
    ax.set_title("speed-up over the baseline; points by cost (cores x GHz, then cache)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "sweep_speedup.png"), dpi=100)
    plt.close(fig)
    md += ["## Speed-up over the baseline", "", "![speed-up](sweep_speedup.png)", ""]

    # Pareto front: geometric-mean metric over the traces against cost.
    pareto_pts = []
    for pt in points:
        rs = [at(t, dict(zip(params, pt))) for t in traces]
        if any(r is None for r in rs):
            continue
        pareto_pts.append((cost(rs[0]), geomean([float(r[m]) for r in rs]), float(rs[0]["cfg.cache_kb"]), pt))
    front = [p for p in pareto_pts
             if not any(q[0] <= p[0] and q[1] <= p[1] and q[2] <= p[2] and (q[0], q[1], q[2]) != (p[0], p[1], p[2]) for q in pareto_pts)]
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.scatter([p[0] for p in pareto_pts], [p[1] for p in pareto_pts], s=[10 + p[2] / 8 for p in pareto_pts], alpha=0.4,
               label="grid points (size: cache KiB)")
    front2d = sorted(p for p in pareto_pts if not any(q[0] <= p[0] and q[1] < p[1] or q[0] < p[0] and q[1] <= p[1] for q in pareto_pts))
    ax.plot([p[0] for p in front2d], [p[1] for p in front2d], "r--", marker="o", label="Pareto front (cost, time)")
    for p in front2d:
        ax.annotate("/".join(p[3]), (p[0], p[1]), fontsize=6, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("cost proxy: cores x core GHz")
    ax.set_ylabel(f"geometric mean {m} over the traces")
    ax.set_yscale("log")
    ax.set_title("frame time against cost")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "sweep_pareto.png"), dpi=100)
    plt.close(fig)
    md += ["## Pareto front", "", "Points no other point beats on cost (cores x GHz), cache KiB and frame time at once:", "",
           "| " + " | ".join(params) + f" | cores x GHz | cache KiB | geomean {m} |", "|---" * (len(params) + 3) + "|"]
    for p in sorted(front):
        md.append("| " + " | ".join(p[3]) + f" | {p[0]:.1f} | {p[2]:.0f} | {p[1]:.1f} |")
    md += ["", "![pareto](sweep_pareto.png)", ""]
    if failed:
        md += ["## Failed jobs", "", "| trace | key | status | error |", "|---|---|---|---|"]
        for r in failed:
            md.append(f"| {r['trace']} | {r['key']} | {r['status']} | {r['error'][:200].replace('|', '/')} |")
    with open(os.path.join(out, "sweep_report.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print(f"sweep_report: wrote {out}/sweep_report.md and {len(params) + 2} charts")


if __name__ == "__main__":
    main()
