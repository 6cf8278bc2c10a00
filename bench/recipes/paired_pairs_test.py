"""Tests of paired_pairs.py (ctest bench_paired_pairs): known differences, refusals, outputs."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "paired_pairs.py")


def write_pairs(path, rows):
    with open(path, "w") as fh:
        for scene, v1, v2, err, true, est_angle in rows:
            fh.write(json.dumps({"scene": scene, "view1": v1, "view2": v2, "rotation_deg": err,
                                 "true_rotation_deg": true, "rotation_angle_deg": est_angle,
                                 "gt_matches_rotation_deg": 1.0}) + "\n")


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)


class PairedPairs(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        d = self.dir.name
        # 100 pairs: true angles 2..200 deg (30 of them <= 60), baseline errors 10..59.5 deg.
        self.base = [(k, 0, 1, 10.0 + 0.5 * k, 2.0 * (k + 1), 1.6 * (k + 1)) for k in range(100)]
        # The variant: every pair 5 deg better, every estimated angle 0.1 of the truth larger.
        self.var = [(s, a, b, e - 5.0, t, x + 0.1 * t) for (s, a, b, e, t, x) in self.base]
        self.b, self.v = os.path.join(d, "base.jsonl"), os.path.join(d, "var.jsonl")
        write_pairs(self.b, self.base)
        write_pairs(self.v, self.var)

    def tearDown(self):
        self.dir.cleanup()

    def test_a_uniform_shift_is_measured_exactly_with_a_degenerate_interval(self):
        out_file = os.path.join(self.dir.name, "out.json")
        r = run(self.b, self.v, "--json", "--json-out", out_file, "--resamples", "200")
        self.assertEqual(r.returncode, 0, r.stderr)
        out = json.loads(r.stdout)
        with open(out_file) as fh:
            self.assertEqual(json.load(fh), out)
        self.assertEqual(out["pairs"], 100)
        self.assertEqual(out["le60_pairs"], 30)
        for k in ("all_median_deg", "le60_median_deg"):
            self.assertAlmostEqual(out["diff"][k], -5.0, places=9)
            self.assertAlmostEqual(out["ci95"][k][0], -5.0, places=9)
            self.assertAlmostEqual(out["ci95"][k][1], -5.0, places=9)
        # Baseline errors under 15: k = 0..9 (10 %); variant (errors 5..54.5) under 15: k = 0..19 (20 %).
        self.assertAlmostEqual(out["baseline"]["all_under_15"], 10.0)
        self.assertAlmostEqual(out["variant"]["all_under_15"], 20.0)
        self.assertAlmostEqual(out["diff"]["all_under_15"], 10.0)
        # <= 60 deg: k = 0..29; under 15 there: baseline k 0..9 of 30, variant k 0..19 of 30.
        self.assertAlmostEqual(out["diff"]["le60_under_15"], 100.0 * 10 / 30)
        self.assertAlmostEqual(out["baseline"]["all_scale"], 0.8)
        self.assertAlmostEqual(out["diff"]["all_scale"], 0.1)

    def test_the_markdown_row_names_the_variant_and_the_counts(self):
        r = run(self.b, self.v, "--name", "leg", "--resamples", "100")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(r.stdout.startswith("| leg | 100 (30 <= 60) | "), r.stdout)
        self.assertIn("-5.0 [-5.0, -5.0]", r.stdout)

    def test_duplicate_draws_count_once(self):
        write_pairs(self.v, self.var + self.var[:10])
        r = run(self.b, self.v, "--json", "--resamples", "100")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(json.loads(r.stdout)["pairs"], 100)

    def test_different_pairs_are_refused(self):
        write_pairs(self.v, self.var[1:])
        r = run(self.b, self.v)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("hold different pairs (1 only in the first, 0 only in the second)", r.stderr)

    def test_a_broken_record_names_the_file_and_line(self):
        with open(self.v, "a") as fh:
            fh.write('{"scene": 1}\n')
        r = run(self.b, self.v)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn(self.v + ":101: not a per-pair record", r.stderr)

    def test_too_few_resamples_are_refused(self):
        r = run(self.b, self.v, "--resamples", "10")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("--resamples must be >= 100", r.stderr)


if __name__ == "__main__":
    unittest.main()
