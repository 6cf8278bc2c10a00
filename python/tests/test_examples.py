#!/usr/bin/python3
"""The python/examples scripts on the fixture's shards: print_shard.py lists every scene and
view, train_one_step.py runs one step of configs/train/host3r_tiny.yaml and changes the weights."""
import os
import re
import subprocess
import sys
import tempfile
import unittest

import torch

from common import require_fixture, source_dir

EXAMPLES = os.path.join(source_dir(), "python", "examples")
sys.path.insert(0, EXAMPLES)
from train_one_step import load_weights  # noqa: E402


def run(*args):
    return subprocess.run([sys.executable] + [str(a) for a in args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, timeout=300)


class ExamplesTest(unittest.TestCase):
    def test_print_shard(self):
        data = os.path.join(require_fixture(), "data")
        r = run(os.path.join(EXAMPLES, "print_shard.py"), data, "--views")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("6 scenes, 28 views", r.stdout)
        self.assertEqual(len(re.findall(r"^scene \d+ \(scene_\d{8}, index \d+\): ellipsoid grasp of synthetic",
                                        r.stdout, re.M)), 6)
        self.assertEqual(len(re.findall(r"^  view \d+: fx ", r.stdout, re.M)), 28)
        self.assertIn("forearm", r.stdout)
        r = run(os.path.join(EXAMPLES, "print_shard.py"), os.path.join(data, "missing"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("shard folder '%s' does not exist" % os.path.join(data, "missing"), r.stderr)

    def test_train_one_step(self):
        data = os.path.join(require_fixture(), "data")
        init = os.path.join(source_dir(), "assets", "models", "host3r-tiny.safetensors")
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "weights.pt")
            r = run(os.path.join(EXAMPLES, "train_one_step.py"), "--data", data, "--threads", "1", "--out", out)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            m = re.search(r"^step 0: 2 pairs at (\d+)x(\d+) .*lr (\S+), loss (\S+), grad norm (\S+), same batch after the step (\S+)$",
                          r.stdout, re.M)
            self.assertIsNotNone(m, r.stdout)
            lr, loss, norm = (float(m.group(i).rstrip(",")) for i in (3, 4, 5))
            self.assertAlmostEqual(lr, 3.0e-4 / 150, delta=1e-9)  # host3r_tiny.yaml: step 0 of a 150-step warm-up
            self.assertTrue(torch.isfinite(torch.tensor([loss, norm])).all())
            self.assertGreater(norm, 0.0)
            trained = torch.load(out)
            ref, _ = load_weights(init)
            self.assertEqual(set(trained), set(ref))
            changed = [k for k in ref if not torch.equal(trained[k], ref[k])]
            self.assertGreater(len(changed), len(ref) // 2)  # an AdamW step moves (nearly) every tensor
            self.assertNotIn("mask_token", changed)


if __name__ == "__main__":
    unittest.main()
