#!/usr/bin/python3
"""Speed against accuracy: runs traces with every fidelity level and sampling
method, measures host time and the error against the detailed level, and
writes a CSV and a chart.

    /usr/bin/python3 analysis/speed_accuracy.py                # committed suite + synthetic + long captures
    /usr/bin/python3 analysis/speed_accuracy.py --reuse        # re-read earlier runs' reports
    /usr/bin/python3 analysis/speed_accuracy.py --only glmark2/terrain

Methods: detailed (the reference), approximate, adaptive, frame sampling,
timing-only sampling (frame sampling with --frames none, so the frames taken
from a representative skip their pixel work) and draw sampling (all three on
top of detailed), and functional (speed only: it has no timing). Errors, per
trace, against detailed:
  frame_cycles   mean over frames of |cycles - detailed| / detailed
  total_cycles   |the run's cycles - detailed| / detailed
  draw_cycles    mean over draws with timing in both runs
  dram_bytes     total DRAM bytes of the run
  block_busy     mean over the main blocks of their total busy cycles
Host time is wall seconds per frame from host.json (the whole process:
start, trace decode, shader compile, simulation and output), the fastest of
--repeat runs (3 by default).

Traces: traces/manifest.tsv (the committed suite), the synthetic and
adversarial scenes written by build/tests/make_synthetic, 100-frame
captures in long-traces/WxH/ (--long-size, default 320x240; made with
traces/capture.sh if missing and glmark2-es2, apitrace and Xvfb are
installed; --no-capture skips them), and with --hd the 1920x1080 captures of
traces/hd.

Writes OUT/speed_accuracy.csv, OUT/speed_accuracy.png (host seconds per
frame, log scale, against frame-cycle error, one point per method per trace
and each method's geometric mean, the Pareto front marked) and prints the
table of geometric means.
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METHODS = [
    ("detailed", ["--fidelity", "detailed"]),
    ("approximate", ["--fidelity", "approximate"]),
    ("adaptive", ["--fidelity", "adaptive"]),
    ("frame sampling", ["--fidelity", "detailed", "--sampling", "frames"]),
    # No frame written: the frames sampling takes from a representative skip their pixel work.
    ("timing-only sampling", ["--fidelity", "detailed", "--sampling", "frames", "--frames", "none"]),
    ("draw sampling", ["--fidelity", "detailed", "--sampling", "draws"]),
    ("functional", ["--fidelity", "functional"]),
]
BLOCKS = ["shader", "texture", "rop", "raster", "clip", "vertex_fetch", "l2", "dram", "cp"]
LONG = ["shading:shading=phong", "jellyfish", "ideas:speed=duration", "texture:texture-filter=mipmap"]


def run(gpusim, trace, out, args, reuse, repeat):
    """Runs `repeat` times (the results are the same each time) and keeps the
    fastest: on a shared host the minimum is the least disturbed figure."""
    best = None
    if not (reuse and os.path.exists(os.path.join(out, "host.json"))):
        os.makedirs(out, exist_ok=True)
        cmd = [gpusim, "run", trace, "-o", out, "-q"] + args
        for _ in range(repeat):
            r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if r.returncode != 0:
                sys.exit(f"speed_accuracy: {' '.join(cmd)} failed:\n{r.stderr}")
            with open(os.path.join(out, "host.json")) as f:
                h = json.load(f)
            if best is None or h["seconds_per_frame"] < best["seconds_per_frame"]:
                best = h
        best["repeats"] = repeat
        with open(os.path.join(out, "host.json"), "w") as f:
            json.dump(best, f, indent=1)
    with open(os.path.join(out, "report.json")) as f:
        report = json.load(f)
    with open(os.path.join(out, "host.json")) as f:
        host = json.load(f)
    return report, host


def rel(a, b):
    return abs(a - b) / b if b else (0.0 if a == b else 1.0)


def mean(xs):
    return sum(xs) / len(xs) if xs else 0.0


def dram_bytes(t):
    return sum(v.get("read", 0) + v.get("write", 0) for v in t["bandwidth"]["dram_bytes"].values())


def errors(r, d):
    fc = [rel(a["timing"]["core_cycles"], b["timing"]["core_cycles"]) for a, b in zip(r["frames"], d["frames"])]
    dc = []
    for fa, fb in zip(r["frames"], d["frames"]):
        for a, b in zip(fa["draws"], fb["draws"]):
            if a.get("timing") and b.get("timing"):
                dc.append(rel(a["timing"]["core_cycles"], b["timing"]["core_cycles"]))
    bb = []
    for blk in BLOCKS:
        b = d["timing"]["blocks"].get(blk, {}).get("busy", 0)
        if b:
            bb.append(rel(r["timing"]["blocks"].get(blk, {}).get("busy", 0), b))
    return {"frame_cycles": mean(fc), "draw_cycles": mean(dc),
            "total_cycles": rel(r["timing"]["core_cycles"], d["timing"]["core_cycles"]),
            "dram_bytes": rel(dram_bytes(r["timing"]), dram_bytes(d["timing"])), "block_busy": mean(bb)}


def traces(args):
    out = []
    with open(os.path.join(ROOT, "traces", "manifest.tsv")) as f:
        for row in csv.DictReader(f, delimiter="\t"):
            out.append(("suite", row["name"], os.path.join(ROOT, "traces", row["trace"])))
    syn = os.path.join(args.out, "synthetic")
    maker = os.path.join(ROOT, "build", "tests", "make_synthetic")
    if os.path.exists(maker):
        subprocess.run([maker, syn], check=True, stdout=subprocess.DEVNULL)
        for n in ["bandwidth", "shader", "contention", "phases", "overdraw", "latency"]:
            out.append(("synthetic", n, os.path.join(syn, n + ".trace")))
    else:
        print(f"speed_accuracy: {maker} not built; no synthetic traces", file=sys.stderr)
    longdir = os.path.join(ROOT, "long-traces", args.long_size)
    manifest = os.path.join(longdir, "manifest.tsv")
    if not os.path.exists(manifest) and not args.no_capture:
        subprocess.run([os.path.join(ROOT, "traces", "capture.sh"), "--size", args.long_size, "--frames", "100", "--out",
                        longdir, "--manifest", manifest, "glmark2"] + LONG, check=False, cwd=ROOT)
    if os.path.exists(manifest):
        with open(manifest) as f:
            for row in csv.DictReader(f, delimiter="\t"):
                out.append(("long", row["name"], os.path.join(ROOT, row["trace"])))
    if args.hd:
        with open(os.path.join(ROOT, "traces", "hd", "manifest.tsv")) as f:
            for row in csv.DictReader(f, delimiter="\t"):
                out.append(("hd", row["name"], os.path.join(ROOT, row["trace"])))
    if args.only:
        out = [t for t in out if any(o in t[2] or o == t[1] for o in args.only)]
    return out


def chart(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.5))
    colours = {"detailed": "black", "approximate": "tab:blue", "adaptive": "tab:green", "frame sampling": "tab:orange",
               "timing-only sampling": "tab:purple", "draw sampling": "tab:red"}
    geo = {}
    for m, c in colours.items():
        pts = [(r["s_per_frame"], 100 * r["frame_cycles"]) for r in rows if r["method"] == m]
        if not pts:
            continue
        ax.scatter([p[0] for p in pts], [max(p[1], 0.01) for p in pts], s=10, color=c, alpha=0.35)
        gx = math.exp(mean([math.log(p[0]) for p in pts]))
        gy = math.exp(mean([math.log(1 + p[1] / 100) for p in pts])) * 100 - 100
        geo[m] = (gx, gy)
        ax.scatter([gx], [max(gy, 0.01)], s=120, color=c, edgecolor="black", label=f"{m} (geo. mean)", zorder=3)
    # Pareto front over the methods' geometric means: nothing both faster and more accurate.
    front = sorted((p for m, p in geo.items() if not any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in geo.values())))
    if len(front) > 1:
        ax.plot([p[0] for p in front], [max(p[1], 0.01) for p in front], "k--", lw=1, label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("host seconds per frame (log)")
    ax.set_ylabel("error in cycles per frame against detailed (%)")
    ax.set_title("gpusim: speed against accuracy")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gpusim", default=os.path.join(ROOT, "build", "gpusim"))
    ap.add_argument("--out", default=os.path.join(ROOT, "speed-out"))
    ap.add_argument("--reuse", action="store_true", help="read the reports of an earlier run where they exist")
    ap.add_argument("--no-capture", action="store_true", help="do not capture the long traces if they are missing")
    ap.add_argument("--long-size", default="320x240", help="window size of the 100-frame captures (default 320x240)")
    ap.add_argument("--hd", action="store_true", help="also the 1920x1080 captures of traces/hd")
    ap.add_argument("--only", nargs="*", help="traces whose name or path contains one of these")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each trace and method; the fastest is kept (default 3)")
    args = ap.parse_args()
    rows = []
    for kind, name, trace in traces(args):
        base = os.path.join(args.out, "runs", kind, name)
        reports = {}
        for m, margs in METHODS:
            reports[m] = run(args.gpusim, trace, os.path.join(base, m.replace(" ", "_")), margs, args.reuse, args.repeat)
        d = reports["detailed"][0]
        for m, _ in METHODS:
            r, h = reports[m]
            row = {"set": kind, "trace": name, "method": m, "frames": h["frames"], "s_per_frame": h["seconds_per_frame"]}
            if m == "functional":
                row.update({"frame_cycles": "", "draw_cycles": "", "total_cycles": "", "dram_bytes": "", "block_busy": ""})
            else:
                row.update(errors(r, d))
                if m in ("frame sampling", "timing-only sampling"):
                    row["detailed_frames"] = len(r["sampling"].get("detailed_frames", []))
                    row["rendered_frames"] = len(r["frames"]) - len(r["sampling"].get("unrendered_frames", []))
            rows.append(row)
        print(f"{kind:<9} {name[:50]:<50} " + " ".join(
            f"{r['method'][:5]}={r['s_per_frame']:.3f}s/{100 * r['frame_cycles']:.1f}%" if r["frame_cycles"] != "" else
            f"{r['method'][:5]}={r['s_per_frame']:.3f}s" for r in rows[-len(METHODS):]), flush=True)
    os.makedirs(args.out, exist_ok=True)
    keys = ["set", "trace", "method", "frames", "s_per_frame", "frame_cycles", "draw_cycles", "total_cycles", "dram_bytes",
            "block_busy", "detailed_frames", "rendered_frames"]
    with open(os.path.join(args.out, "speed_accuracy.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    timed = [r for r in rows if r["method"] != "functional"]
    chart(timed, os.path.join(args.out, "speed_accuracy.png"))
    print()
    print(f"{'method':<20} {'set':<10} {'traces':>6} {'s/frame':>8} {'speedup':>8} {'frame cyc':>10} {'draw cyc':>9} "
          f"{'total cyc':>9} {'DRAM B':>7} {'busy':>6} {'max frame':>10}")
    for kind in ["suite", "synthetic", "long", "hd", "all"]:
        for m, _ in METHODS:
            sel = [r for r in rows if r["method"] == m and (kind == "all" or r["set"] == kind)]
            if not sel:
                continue
            det = {(r["set"], r["trace"]): r["s_per_frame"] for r in rows if r["method"] == "detailed" and (kind == "all" or r["set"] == kind)}
            g = lambda k: math.exp(mean([math.log(1 + r[k]) for r in sel])) - 1
            sp = math.exp(mean([math.log(det[(r["set"], r["trace"])] / r["s_per_frame"]) for r in sel]))
            spf = math.exp(mean([math.log(r["s_per_frame"]) for r in sel]))
            if m == "functional":
                print(f"{m:<20} {kind:<10} {len(sel):>6} {spf:>8.3f} {sp:>7.2f}x")
            else:
                print(f"{m:<20} {kind:<10} {len(sel):>6} {spf:>8.3f} {sp:>7.2f}x {100 * g('frame_cycles'):>9.2f}% "
                      f"{100 * g('draw_cycles'):>8.2f}% {100 * g('total_cycles'):>8.2f}% {100 * g('dram_bytes'):>6.2f}% "
                      f"{100 * g('block_busy'):>5.2f}% "
                      f"{100 * max(r['frame_cycles'] for r in sel):>9.1f}%")
    print(f"\nwrote {os.path.join(args.out, 'speed_accuracy.csv')} and {os.path.join(args.out, 'speed_accuracy.png')}")


if __name__ == "__main__":
    main()
