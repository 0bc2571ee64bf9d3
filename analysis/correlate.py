#!/usr/bin/python3
"""Correlation with a real GPU: per-draw GPU times measured on hardware
against the simulator's per-draw times for the same trace.

    apitrace replay --pgpu TRACE > gpu.prof            # on the GPU to compare with
    ./build/gpusim run TRACE -o out --config GPU.yaml   # a config describing that GPU
    /usr/bin/python3 analysis/correlate.py gpu.prof out/report.json -o corr/

The profile is what `apitrace replay --pgpu` (glretrace's profiler) prints:
a header naming the columns ("# call no gpu_start gpu_dura cpu_start ..."),
one "call NO GPU_START GPU_DURATION ... NAME" line per call, nanoseconds,
and "frame_end" after each frame. Draw calls are matched by call number to
the report's draws (the report names each draw's call); frames by order.

Measures (the ones GPU simulator validation uses: Accel-Sim and CRISP report
the mean absolute percentage error and the rank correlation):
  MAPE        mean over draws of |simulated - measured| / measured
  Spearman    rank correlation of simulated and measured per-draw times
              (ties take their mean rank): whether the simulator orders the
              draws as the hardware does, whatever the absolute scale
  Pearson     linear correlation of the two
  scale       the least-squares factor simulated * k ~ measured, and the
              MAPE after that scaling (a clock or width mismatch shows as a
              scale far from 1 with a small scaled MAPE)
and the same per frame (the frame's GPU time: its draws' and other calls'
GPU durations; the simulator's frame time).

The simulator's per-draw time is its span (`timing.time_ns`, launch to
retirement) by default, which is what a timer query around one draw
measures; `--measure own` takes `own_core_cycles` instead, the time the draw
added to its frame (they differ when draws overlap in the pipe,
cp.draws_in_flight > 1). Draws with no timing in the report (functional
level, or estimated by sampling and `--simulated-only`) are left out, and
so are the frames before `--from-frame` (default 1: a replay's first frame
carries its start-up, and on a new X11 window llvmpipe's first timer
readings are garbage).

Writes OUT/correlation.json (every draw matched, both times, and the
measures), OUT/correlation.md (the measures) and OUT/correlation.png (a
log-log scatter of simulated against measured per-draw time with y = x), and
prints the measures.
"""

import argparse
import json
import math
import os
import sys


class Bad(Exception):
    pass


def read_profile(path):
    """Calls (no, gpu_duration_ns, name) and frame ends (index into calls)."""
    try:
        lines = open(path, encoding="utf-8", errors="replace").read().splitlines()
    except OSError as e:
        raise Bad(f"{path}: {e.strerror}")
    cols = None
    calls, frame_ends = [], []
    for n, line in enumerate(lines, 1):
        words = line.split()
        if not words:
            continue
        if words[0] == "#":
            if len(words) > 2 and words[1] == "call":
                cols = words[2:]  # "no gpu_start gpu_dura ... name"
            continue
        if words[0] == "frame_end":
            frame_ends.append(len(calls))
            continue
        if words[0] != "call":
            continue
        if cols is None:
            raise Bad(f"{path} line {n}: a call before the '# call no gpu_start gpu_dura ...' "
                      "header (is this the output of apitrace replay --pgpu?)")
        if len(words) < len(cols) + 1:
            raise Bad(f"{path} line {n}: {len(words) - 1} fields, expected {len(cols)} "
                      f"({' '.join(cols)})")
        field = dict(zip(cols, words[1:]))
        try:
            no = int(field["no"])
            dura = int(field["gpu_dura"])
        except (KeyError, ValueError):
            raise Bad(f"{path} line {n}: expected integers in the 'no' and 'gpu_dura' columns")
        calls.append((no, dura, field.get("name", "")))
    if cols is None:
        raise Bad(f"{path}: no '# call no gpu_start gpu_dura ...' header: expected the output "
                  "of apitrace replay --pgpu")
    if "gpu_dura" not in cols:
        raise Bad(f"{path}: the header has no gpu_dura column")
    if not any(d > 0 for _, d, _ in calls):
        raise Bad(f"{path}: every GPU duration is 0: the replay measured no GPU time (replay "
                  "with --pgpu on a driver with GL_ARB_timer_query)")
    return calls, frame_ends


def read_report(path, measure, simulated_only, from_frame):
    try:
        r = json.load(open(path))
    except OSError as e:
        raise Bad(f"{path}: {e.strerror}")
    except json.JSONDecodeError as e:
        raise Bad(f"{path}: not JSON ({e})")
    if r.get("timing") is None:
        raise Bad(f"{path}: no timing (the run was at the functional level)")
    clock_mhz = float(r["config"]["gpu.core_clock_mhz"])
    draws, frames = {}, []
    for f in r["frames"]:
        t = f.get("timing")
        frames.append(None if t is None else t["time_ns"])
        if f["index"] < from_frame:
            continue
        for d in f["draws"]:
            t = d.get("timing")
            if t is None or (simulated_only and d.get("level") == "estimated"):
                continue
            if measure == "own":
                if "own_core_cycles" not in t:
                    continue
                ns = t["own_core_cycles"] * 1000.0 / clock_mhz
            else:
                ns = t["time_ns"]
            draws[int(d["call"])] = (ns, f["index"], d.get("program"))
    return draws, frames


def ranks(xs):
    order = sorted(range(len(xs)), key=lambda i: xs[i])
    r = [0.0] * len(xs)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and xs[order[j + 1]] == xs[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2.0 + 1.0
        i = j + 1
    return r


def pearson(a, b):
    n = len(a)
    if n < 2:
        return None
    ma, mb = sum(a) / n, sum(b) / n
    sab = sum((x - ma) * (y - mb) for x, y in zip(a, b))
    saa = sum((x - ma) ** 2 for x in a)
    sbb = sum((y - mb) ** 2 for y in b)
    if saa == 0 or sbb == 0:
        return None
    return sab / math.sqrt(saa * sbb)


def measures(sim, hw):
    """The measures of paired times (hw > 0)."""
    n = len(sim)
    if n == 0:
        return {"count": 0}
    mape = sum(abs(s - h) / h for s, h in zip(sim, hw)) / n
    k = sum(s * h for s, h in zip(sim, hw)) / sum(s * s for s in sim) if any(sim) else None
    out = {
        "count": n,
        "mape": mape,
        "spearman": pearson(ranks(sim), ranks(hw)),
        "pearson": pearson(sim, hw),
        "scale": k,
        "scaled_mape": (sum(abs(s * k - h) / h for s, h in zip(sim, hw)) / n) if k else None,
    }
    return out


def correlate(profile, report, measure="span", simulated_only=False, from_frame=1):
    calls, frame_ends = read_profile(profile)
    draws, sim_frames = read_report(report, measure, simulated_only, from_frame)
    by_call = {no: (d, name) for no, d, name in calls}
    pairs, missing = [], []
    for call, (ns, frame, program) in sorted(draws.items()):
        if call not in by_call:
            missing.append(call)
            continue
        hw, name = by_call[call]
        if not name.startswith("gl") or "Draw" not in name:
            raise Bad(f"{profile}: call {call} is {name}, but the report has a draw there: the "
                      "profile and the report are of different traces")
        if hw <= 0:
            continue  # too short for the timer, or not measured
        pairs.append({"call": call, "frame": frame, "program": program, "name": name,
                      "measured_ns": hw, "simulated_ns": ns})
    if missing and len(missing) == len(draws):
        raise Bad(f"{profile}: none of the report's {len(draws)} draws (calls {missing[0]}, ...) "
                  "is in the profile: the profile and the report are of different traces")
    # Frames: GPU time of each frame's calls, against the simulator's.
    hw_frames, begin = [], 0
    for end in frame_ends:
        hw_frames.append(sum(d for _, d, _ in calls[begin:end]))
        begin = end
    fpairs = []
    for i, (h, s) in enumerate(zip(hw_frames, sim_frames)):
        if i >= from_frame and h > 0 and s is not None:
            fpairs.append({"frame": i, "measured_ns": h, "simulated_ns": s})
    return {
        "profile": profile,
        "report": report,
        "measure": measure,
        "from_frame": from_frame,
        "draws": pairs,
        "unmatched_draw_calls": missing,
        "frames": fpairs,
        "per_draw": measures([p["simulated_ns"] for p in pairs], [p["measured_ns"] for p in pairs]),
        "per_frame": measures([p["simulated_ns"] for p in fpairs],
                              [p["measured_ns"] for p in fpairs]),
    }


def fmt(x, pct=False):
    if x is None:
        return "n/a"
    return f"{100 * x:.1f}%" if pct else f"{x:.3f}"


def markdown(c):
    lines = ["# Correlation with measured GPU times", "",
             f"Profile `{c['profile']}`, report `{c['report']}`, simulated time: {c['measure']}.",
             "", "| | count | MAPE | Spearman | Pearson | scale | MAPE after scale |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for label, m in (("draws", c["per_draw"]), ("frames", c["per_frame"])):
        lines.append(f"| {label} | {m['count']} | {fmt(m.get('mape'), True)} | "
                     f"{fmt(m.get('spearman'))} | {fmt(m.get('pearson'))} | "
                     f"{fmt(m.get('scale'))} | {fmt(m.get('scaled_mape'), True)} |")
    if c["unmatched_draw_calls"]:
        lines += ["", f"{len(c['unmatched_draw_calls'])} draws of the report are not in the "
                  "profile (apitrace's profiler leaves out calls it did not time)."]
    return "\n".join(lines) + "\n"


def plot(c, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    xs = [p["measured_ns"] / 1000.0 for p in c["draws"]]
    ys = [p["simulated_ns"] / 1000.0 for p in c["draws"]]
    fig, ax = plt.subplots(figsize=(5.5, 5))
    if xs:
        ax.scatter(xs, ys, s=12, alpha=0.7)
        lo, hi = min(xs + ys), max(xs + ys)
        ax.plot([lo, hi], [lo, hi], color="grey", lw=1, label="y = x")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.legend()
    m = c["per_draw"]
    ax.set_title(f"per draw: MAPE {fmt(m.get('mape'), True)}, "
                 f"Spearman {fmt(m.get('spearman'))}")
    ax.set_xlabel("measured GPU time (us)")
    ax.set_ylabel(f"simulated time (us, {c['measure']})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("profile", help="apitrace replay --pgpu output")
    ap.add_argument("report", help="gpusim run's report.json for the same trace")
    ap.add_argument("-o", "--out", required=True, help="output folder")
    ap.add_argument("--measure", choices=["span", "own"], default="span",
                    help="the simulator's per-draw time: span (launch to retirement, default) "
                    "or own (the time the draw added to its frame)")
    ap.add_argument("--simulated-only", action="store_true",
                    help="leave out draws that draw sampling estimated")
    ap.add_argument("--from-frame", type=int, default=1,
                    help="the first frame compared (default 1: frame 0 carries the replay's "
                    "start-up)")
    ap.add_argument("--no-plot", action="store_true")
    a = ap.parse_args()
    try:
        c = correlate(a.profile, a.report, a.measure, a.simulated_only, a.from_frame)
    except Bad as e:
        print(f"correlate.py: {e}", file=sys.stderr)
        return 1
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "correlation.json"), "w") as f:
        json.dump(c, f, indent=1)
    md = markdown(c)
    with open(os.path.join(a.out, "correlation.md"), "w") as f:
        f.write(md)
    if not a.no_plot:
        plot(c, os.path.join(a.out, "correlation.png"))
    sys.stdout.write(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
