#!/usr/bin/python3
"""PairDataset in torch DataLoaders with num_workers=2 (fork after the parent has read the
shards, and spawn, which pickles the dataset): the batches equal the items read directly."""
import os
import unittest

import numpy as np
import torch
from torch.utils.data import DataLoader

from common import cases, require_fixture
from host3r_data import PairDataset


class LoaderTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(1)
        c = cases()["pairs"]["full"]
        cls.pps = c["pairs_per_step"]
        cls.ds = PairDataset.from_config(os.path.join(require_fixture(), "data"), c["data"], c["seed"],
                                         pairs_per_step=cls.pps, length=c["count"])
        cls.direct = [cls.ds[k] for k in range(len(cls.ds))]  # also leaves h5py handles open in this process

    def check_loader(self, context):
        loader = DataLoader(self.ds, batch_size=self.pps, shuffle=False, num_workers=2,
                            multiprocessing_context=context)
        seen = 0
        for b, batch in enumerate(loader):
            self.assertEqual(len(batch), 2)
            for i, view in enumerate(batch):
                self.assertEqual(tuple(view["img"].shape[:2]), (self.pps, 3))
                for j in range(self.pps):
                    ref = self.direct[b * self.pps + j][i]
                    for key in ("img", "pts3d", "valid_mask", "camera_pose", "camera_intrinsics", "depthmap"):
                        got = view[key][j].numpy()
                        want = ref[key].numpy() if torch.is_tensor(ref[key]) else ref[key]
                        np.testing.assert_array_equal(got, want, "%s batch %d item %d view %d %s" % (context, b, j, i, key))
                    self.assertEqual(view["label"][j], ref["label"])
            seen += self.pps
        self.assertEqual(seen, len(self.ds))

    def test_two_fork_workers(self):
        self.check_loader("fork")

    def test_two_spawn_workers(self):
        self.check_loader("spawn")


if __name__ == "__main__":
    unittest.main()
