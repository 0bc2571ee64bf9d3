"""What the study scripts (analysis/*_study.py) share: running gpusim on a
capture, and writing a study's Markdown with its first-principles verdict."""

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_gpusim(gpusim, trace, out_dir, *options):
    """`gpusim run TRACE -o OUT_DIR -q OPTIONS...`; returns the report."""
    subprocess.run([gpusim, "run", trace, "-o", out_dir, "-q", *options], check=True)
    with open(os.path.join(out_dir, "report.json")) as f:
        return json.load(f)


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
