#!/usr/bin/python3
"""host3r_data.Rng is core::Rng bit for bit: Philox known answers (core/util/rng_test.cpp) and
every method's draws against the C++ generator (fixture: host3r_data_dump dump-rng)."""
import json
import os
import unittest

from common import cases, require_fixture
from host3r_data.rng import Rng, philox4x32


class RngTest(unittest.TestCase):
    def test_philox_known_answers(self):
        self.assertEqual(philox4x32((0, 0, 0, 0), (0, 0)), (0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8))
        self.assertEqual(philox4x32((0xffffffff,) * 4, (0xffffffff, 0xffffffff)),
                         (0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd))
        self.assertEqual(philox4x32((0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344), (0xa4093822, 0x299f31d0)),
                         (0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1))

    def test_every_method_matches_cpp(self):
        c = cases()["rng"]
        with open(os.path.join(require_fixture(), "cpp", "rng.json")) as f:
            ref = json.load(f)
        self.assertTrue(ref["fused"], "this C++ build rounds lo + (hi - lo) u in Rng::uniform(lo, hi) twice (no fused "
                        "multiply-add: HOST3R_NATIVE=OFF or a CPU without FMA); host3r_data follows the default build")
        base = Rng(c["seed"], c["stream"]).substream(c["sub"])
        self.assertEqual(base.stream, ref["stream"])
        for name, draw in (("next_u64", lambda r: r.next_u64()), ("uniform", lambda r: r.uniform()),
                           ("uniform_int", lambda r: r.uniform_int(-3, 1000)), ("normal", lambda r: r.normal()),
                           ("bernoulli", lambda r: r.bernoulli(0.3))):
            r = Rng(c["seed"], c["stream"]).substream(c["sub"])
            got = [draw(r) for _ in range(c["n"])]
            self.assertEqual(got, ref[name], name)  # exact: same bits, same doubles
        r = Rng(c["seed"], c["stream"]).substream(c["sub"])
        mixed = []
        for _ in range(c["n"]):
            mixed += [r.next_u32(), r.uniform(-2.0, 5.0), r.uniform_int(0, 6), r.normal(1.0, 0.5)]
        self.assertEqual(mixed, ref["mixed"])

    def test_refuses_out_of_range_seeds(self):
        with self.assertRaises(ValueError):
            Rng(-1)
        with self.assertRaises(ValueError):
            Rng(1, 1 << 64)


if __name__ == "__main__":
    unittest.main()
