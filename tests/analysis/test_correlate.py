#!/usr/bin/python3
"""analysis/correlate.py: the measures on profiles of our own making, whose
answers are known, and end to end on a profile apitrace's profiler wrote
(llvmpipe replaying traces/scenes/postprocess.trace with --pgpu).

    /usr/bin/python3 tests/analysis/test_correlate.py GPUSIM_BINARY
"""

import json
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "analysis"))
import correlate  # noqa: E402

GPUSIM = None
HEADER = ("# call no gpu_start gpu_dura cpu_start cpu_dura vsize_start vsize_dura rss_start "
          "rss_dura pixels program name\n")


def write(d, name, text):
    p = os.path.join(d, name)
    with open(p, "w") as f:
        f.write(text)
    return p


def report(draws_ns, frames=2):
    """A report of `frames` frames, each with draws at calls 10 k + 1 taking draws_ns[k] ns
    (1 GHz: cycles = ns)."""
    fr = []
    for f in range(frames):
        ds = [{"call": 100 * f + 10 * k + 1, "program": 3, "level": "detailed",
               "timing": {"time_ns": float(ns), "own_core_cycles": int(ns) // 2}}
              for k, ns in enumerate(draws_ns)]
        fr.append({"index": f, "draws": ds, "timing": {"time_ns": float(sum(draws_ns))}})
    return {"config": {"gpu.core_clock_mhz": "1000"}, "timing": {}, "frames": fr}


def profile(draws_ns, frames=2):
    lines = [HEADER]
    for f in range(frames):
        for k, ns in enumerate(draws_ns):
            call = 100 * f + 10 * k + 1
            lines.append(f"call {call - 1} 0 0 0 0 0 0 0 0 0 0 glUniform1f\n")
            lines.append(f"call {call} {1000 * k} {ns} 0 0 0 0 0 0 0 3 glDrawArrays\n")
        lines.append("frame_end\n")
    return "".join(lines)


class Measures(unittest.TestCase):
    def test_twice_as_slow_hardware_is_fifty_percent_off_in_order_at_scale_two(self):
        with tempfile.TemporaryDirectory() as d:
            sim = [100, 400, 250, 1000]
            rp = write(d, "r.json", json.dumps(report(sim)))
            pp = write(d, "p.prof", profile([2 * x for x in sim]))
            c = correlate.correlate(pp, rp, from_frame=0)
            m = c["per_draw"]
            self.assertEqual(m["count"], 8)
            # |s - 2 s| / 2 s = 1/2 for every draw.
            self.assertAlmostEqual(m["mape"], 0.5)
            self.assertAlmostEqual(m["spearman"], 1.0)
            self.assertAlmostEqual(m["pearson"], 1.0)
            self.assertAlmostEqual(m["scale"], 2.0)
            self.assertAlmostEqual(m["scaled_mape"], 0.0)
            self.assertEqual(c["per_frame"]["count"], 2)
            self.assertAlmostEqual(c["per_frame"]["mape"], 0.5)

    def test_reversed_order_has_rank_correlation_minus_one(self):
        with tempfile.TemporaryDirectory() as d:
            rp = write(d, "r.json", json.dumps(report([1, 2, 3, 4, 5])))
            pp = write(d, "p.prof", profile([50, 40, 30, 20, 10]))
            m = correlate.correlate(pp, rp, from_frame=0)["per_draw"]
            self.assertAlmostEqual(m["spearman"], -1.0)

    def test_ties_take_their_mean_rank(self):
        self.assertEqual(correlate.ranks([5, 1, 5, 3]), [3.5, 1.0, 3.5, 2.0])

    def test_from_frame_leaves_out_the_first_frames(self):
        with tempfile.TemporaryDirectory() as d:
            rp = write(d, "r.json", json.dumps(report([10, 20], frames=3)))
            pp = write(d, "p.prof", profile([10, 20], frames=3))
            c = correlate.correlate(pp, rp, from_frame=1)
            self.assertEqual(c["per_draw"]["count"], 4)
            self.assertEqual([f["frame"] for f in c["frames"]], [1, 2])
            self.assertAlmostEqual(c["per_draw"]["mape"], 0.0)

    def test_own_time_is_the_time_the_draw_added(self):
        with tempfile.TemporaryDirectory() as d:
            rp = write(d, "r.json", json.dumps(report([100, 200])))
            pp = write(d, "p.prof", profile([50, 100]))
            m = correlate.correlate(pp, rp, measure="own", from_frame=0)["per_draw"]
            self.assertAlmostEqual(m["mape"], 0.0)


class BadInput(unittest.TestCase):
    def check(self, prof_text, rep, message):
        with tempfile.TemporaryDirectory() as d:
            rp = write(d, "r.json", json.dumps(rep))
            pp = write(d, "p.prof", prof_text)
            with self.assertRaises(correlate.Bad) as e:
                correlate.correlate(pp, rp)
            self.assertIn(message, str(e.exception))

    def test_a_file_that_is_not_a_profile(self):
        self.check("hello\n", report([1]), "apitrace replay --pgpu")

    def test_a_profile_without_gpu_times(self):
        self.check(HEADER + "call 1 0 0 5 5 0 0 0 0 0 3 glDrawArrays\nframe_end\n", report([1]),
                   "no GPU time")

    def test_a_profile_of_another_trace(self):
        self.check(HEADER + "call 11 0 7 0 0 0 0 0 0 0 3 glClear\nframe_end\n" * 2, report([1]),
                   "different traces")

    def test_a_truncated_line(self):
        self.check(HEADER + "call 11 0 7 0\n", report([1]), "line 2: 4 fields")


class EndToEnd(unittest.TestCase):
    def test_llvmpipe_profile_of_postprocess_against_our_run(self):
        trace = os.path.join(ROOT, "traces/scenes/postprocess.trace")
        prof = os.path.join(ROOT, "tests/data/correlate/postprocess.llvmpipe.prof")
        with tempfile.TemporaryDirectory() as d:
            subprocess.run([GPUSIM, "run", trace, "-q", "-o", os.path.join(d, "run")], check=True)
            out = os.path.join(d, "corr")
            r = subprocess.run([sys.executable, os.path.join(ROOT, "analysis/correlate.py"), prof,
                                os.path.join(d, "run/report.json"), "-o", out],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            c = json.load(open(os.path.join(out, "correlation.json")))
            # Frames 1-3 of the capture, 12 draws each, every one timed by the profiler.
            self.assertEqual(c["per_draw"]["count"], 36)
            self.assertEqual(c["unmatched_draw_calls"], [])
            self.assertEqual(len(c["frames"]), 3)
            rep = json.load(open(os.path.join(d, "run/report.json")))
            first = rep["frames"][1]["draws"][0]
            pair = next(p for p in c["draws"] if p["call"] == first["call"])
            self.assertEqual(pair["simulated_ns"], first["timing"]["time_ns"])
            self.assertTrue(os.path.getsize(os.path.join(out, "correlation.png")) > 1000)
            self.assertIn("| draws | 36 |", open(os.path.join(out, "correlation.md")).read())


if __name__ == "__main__":
    GPUSIM = sys.argv.pop(1)
    unittest.main()
