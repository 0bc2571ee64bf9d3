"""What the study scripts (analysis/*_study.py) share: running gpusim on a
capture, and writing a study's Markdown with its first-principles verdict."""

import argparse
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def study_args(doc, *extra):
    """A study's command line: --gpusim and --out, then `extra` as
    (flag, default) pairs; parses it and makes the output folder."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gpusim", default=os.path.join(ROOT, "build", "gpusim"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "studies"))
    for flag, default in extra:
        ap.add_argument(flag, default=default)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    return args


def run_gpusim(gpusim, trace, out_dir, *options):
    """`gpusim run TRACE -o OUT_DIR -q OPTIONS...`; returns the report."""
    subprocess.run([gpusim, "run", trace, "-o", out_dir, "-q", *options], check=True)
    with open(os.path.join(out_dir, "report.json")) as f:
        return json.load(f)


def psnr(run_dir, ref_dir, frames):
    """Mean PSNR (dB, RGB, 99 for identical frames) of a run's frames against
    the reference frames in ref_dir."""
    import matplotlib.image as mpimg
    import numpy as np
    vals = []
    for f in frames:
        name = f"frame_{f:04d}.png"
        a = mpimg.imread(os.path.join(run_dir, "frames", name))[..., :3].astype(np.float64)
        b = mpimg.imread(os.path.join(ref_dir, name))[..., :3].astype(np.float64)
        mse = float(np.mean((np.round(a * 255) - np.round(b * 255)) ** 2))
        vals.append(99.0 if mse == 0 else 10 * math.log10(255 ** 2 / mse))
    return round(sum(vals) / len(vals), 2)


def finish(path, md, failures, script):
    """Writes the study (with the failed checks, if any), prints it, and
    exits non-zero when a first-principles check failed."""
    if failures:
        md = md + ["**First-principles checks failed:**", ""] + [f"- {x}" for x in failures]
    with open(path, "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))
    if failures:
        sys.exit(f"{script}: " + "; ".join(failures))
