#!/usr/bin/python3
"""host3r_data.PairDataset against the C++ trainer: for the same (seed, index) the same scene,
views, crops and jitter, the ground truth pts1 / pts2 (view 1's camera frame) within 1e-6 and
identical valid masks (host3r_data_dump dump-pairs: draw_items and draw_validation_pairs);
every view's pts3d reprojects onto its pixel with its K; the DUSt3R view format."""
import json
import os
import unittest

import numpy as np
import torch

from common import cases, require_fixture
from host3r_data import LABEL_FOREARM, PairDataset

PTS_TOL = 1e-6
# img: RGB bilinear is computed in float64 as in C++; the colour jitter runs in float32, where
# the compiler may fuse multiply-adds and numpy sums the mean luma pairwise (C++: in order).
IMG_TOL = 1e-5


def dataset(name, **kw):
    c = cases()["pairs"][name]
    return PairDataset.from_config(os.path.join(require_fixture(), "data"), c["data"], c["seed"], split=c["split"],
                                   pairs_per_step=c["pairs_per_step"], length=c["count"], **kw), c


def cpp_pair(name, k):
    d = os.path.join(require_fixture(), "cpp", name, "pair_%d" % k)
    with open(os.path.join(d, "meta.json")) as f:
        meta = json.load(f)
    arrays = {n: np.load(os.path.join(d, n + ".npy")) for n in ("pts1", "pts2", "valid1", "valid2", "img1", "img2")}
    return meta, arrays


def to_cam1(view1, view):
    """A view's world points in view 1's camera frame (DUSt3R's loss does the same with
    inv(camera_pose)); 0 where not valid, as the C++ ground truth."""
    cam1_from_world = np.linalg.inv(view1["camera_pose"].astype(np.float64))
    p = view["pts3d"].astype(np.float64) @ cam1_from_world[:3, :3].T + cam1_from_world[:3, 3]
    p[~view["valid_mask"]] = 0.0
    return p


class PairsTest(unittest.TestCase):
    def compare_case(self, name):
        ds, c = dataset(name)
        self.assertEqual(len(ds), c["count"])
        for k in range(c["count"]):
            meta, ref = cpp_pair(name, k)
            p = ds.pair(k)
            what = "%s pair %d" % (name, k)
            self.assertEqual((p.scene, p.views[0], p.views[1]), (meta["scene"], meta["view1"], meta["view2"]), what)
            self.assertAlmostEqual(p.covisibility, meta["covisibility"], delta=1e-12, msg=what)
            self.assertEqual((p.view1.width, p.view1.height), (meta["width"], meta["height"]), what)
            np.testing.assert_allclose(p.view1.K.reshape(-1), meta["K1"], rtol=0, atol=1e-9, err_msg=what)
            np.testing.assert_allclose(p.view2.K.reshape(-1), meta["K2"], rtol=0, atol=1e-9, err_msg=what)
            views = ds[k]
            for i, (v, aug) in enumerate(zip(views, (p.view1, p.view2))):
                n = str(i + 1)
                np.testing.assert_array_equal(v["valid_mask"], ref["valid" + n].astype(bool), what + " valid" + n)
                self.assertGreater(int(v["valid_mask"].sum()), 0, what)
                pts = to_cam1(views[0], v)
                np.testing.assert_allclose(pts, ref["pts" + n], rtol=0, atol=PTS_TOL, err_msg=what + " pts" + n)
                np.testing.assert_allclose(v["img"].numpy(), ref["img" + n], rtol=0, atol=IMG_TOL,
                                           err_msg=what + " img" + n)
            g1, g2 = p.points_in_view1()
            np.testing.assert_allclose(g1, ref["pts1"], rtol=0, atol=PTS_TOL)
            np.testing.assert_allclose(g2, ref["pts2"], rtol=0, atol=PTS_TOL)

    def test_full_crop_training_pairs_equal_cpp(self):
        self.compare_case("full")

    def test_hand_object_crop_training_pairs_equal_cpp(self):
        self.compare_case("hand_object")

    def test_validation_pairs_equal_cpp(self):
        self.compare_case("validation")

    def test_both_resolutions_and_several_scenes_are_drawn(self):
        # The comparison above covers what the fixture draws; make sure that is not degenerate.
        ds, c = dataset("full")
        sizes = {tuple(ds[k][0]["true_shape"]) for k in range(c["count"])}
        self.assertEqual(sizes, {(96, 128), (128, 96)})
        scenes = {ds.pair(k).scene for k in range(c["count"])}
        self.assertGreater(len(scenes), 2)

    def check_reprojection(self, name, strict):
        ds, c = dataset(name)
        scales = []
        for k in range(c["count"]):
            for v in ds[k]:
                cam_from_world = np.linalg.inv(v["camera_pose"].astype(np.float64))
                K = v["camera_intrinsics"].astype(np.float64)
                ys, xs = np.nonzero(v["valid_mask"])
                p = v["pts3d"][ys, xs].astype(np.float64) @ cam_from_world[:3, :3].T + cam_from_world[:3, 3]
                np.testing.assert_allclose(p[:, 2], v["depthmap"][ys, xs], rtol=1e-6)
                uv = p @ K.T
                du, dv = np.abs(uv[:, 0] / uv[:, 2] - xs), np.abs(uv[:, 1] / uv[:, 2] - ys)
                s = float(v["crop_scale"])
                scales.append(s)
                # A target pixel's point is its nearest source pixel's (as in the C++ trainer):
                # at most half a source pixel away on each axis, 0.5 * s target pixels.
                what = "%s pair %d (scale %.3f)" % (name, k, s)
                self.assertLessEqual(max(du.max(), dv.max()), 0.5 * s + 1e-4, what)
                if strict:
                    self.assertLessEqual(np.hypot(du, dv).max(), 0.5, what)
                self.assertFalse((v["valid_mask"] & (v["labels"] == LABEL_FOREARM)).any())
                self.assertFalse((v["valid_mask"] & (v["labels"] == 0)).any())
                self.assertTrue(np.all(v["depthmap"][~v["valid_mask"]] == 0))
                self.assertTrue(np.all(v["pts3d"][~v["valid_mask"]] == 0))
        return scales

    def test_pts3d_reprojects_within_half_a_pixel_when_downscaled(self):
        # 256 x 192 shards cropped to 128 x 96 with zoom <= 1.3: s <= 0.65, so every point lies
        # within 0.5 px (Euclidean) of its pixel.
        for name in ("full", "validation"):
            self.assertLessEqual(max(self.check_reprojection(name, strict=True)), 0.65 + 1e-6)

    def test_pts3d_reprojects_within_half_a_source_pixel_when_zoomed(self):
        scales = self.check_reprojection("hand_object", strict=False)
        self.assertGreater(max(scales), 1.0)  # the hand-object crop does zoom in here

    def test_dust3r_view_format(self):
        ds, _ = dataset("full")
        v1, v2 = ds[0]
        H, W = v1["valid_mask"].shape
        for v in (v1, v2):
            self.assertIsInstance(v["img"], torch.Tensor)
            self.assertEqual(tuple(v["img"].shape), (3, H, W))
            self.assertEqual(v["img"].dtype, torch.float32)
            self.assertGreaterEqual(float(v["img"].min()), -1.0)
            self.assertLessEqual(float(v["img"].max()), 1.0)
            self.assertEqual(v["depthmap"].dtype, np.float32)
            self.assertEqual(v["pts3d"].shape, (H, W, 3))
            self.assertEqual(v["pts3d"].dtype, np.float32)
            self.assertEqual(v["valid_mask"].dtype, np.bool_)
            self.assertEqual(v["camera_pose"].shape, (4, 4))
            self.assertEqual(v["camera_intrinsics"].shape, (3, 3))
            np.testing.assert_array_equal(v["true_shape"], np.array([H, W], dtype=np.int32))
            self.assertEqual(v["dataset"], "MvObMan")
            self.assertRegex(v["label"], r"^(land|port)_\d{5}\.h5:scene_\d{8}$")
            self.assertRegex(v["instance"], r"^view_\d{2}$")
        p = ds.pair(0)
        scene = ds.shards[p.shards_scene]
        for v, i in zip((v1, v2), p.views):
            np.testing.assert_allclose(v["camera_pose"] @ scene.views[i].cam_from_world.astype(np.float32), np.eye(4),
                                       atol=1e-6)

    def test_deterministic_per_seed_and_index(self):
        a, _ = dataset("hand_object")
        b, _ = dataset("hand_object")
        for k in (3, 0, 5):
            for va, vb in zip(a[k], b[k]):
                np.testing.assert_array_equal(va["pts3d"], vb["pts3d"])
                np.testing.assert_array_equal(va["img"].numpy(), vb["img"].numpy())
        c = cases()["pairs"]["hand_object"]
        other = PairDataset.from_config(os.path.join(require_fixture(), "data"), c["data"], c["seed"] + 1,
                                        pairs_per_step=c["pairs_per_step"], length=c["count"])
        self.assertFalse(all(np.array_equal(other[k][0]["img"].numpy(), a[k][0]["img"].numpy()) for k in range(4)))

    def test_options_are_checked(self):
        data = os.path.join(require_fixture(), "data")
        with self.assertRaisesRegex(ValueError, "multiples of 16"):
            PairDataset(data, size=(100, 96))
        with self.assertRaisesRegex(ValueError, "expected 'full' or 'hand-object', got 'centre'"):
            PairDataset(data, crop="centre")
        with self.assertRaisesRegex(ValueError, "data.max_zoom"):
            PairDataset(data, max_zoom=5.0)
        with self.assertRaisesRegex(ValueError, "data.unknown_key: unknown key"):
            PairDataset.from_config(data, {"unknown_key": 1}, seed=0)


if __name__ == "__main__":
    unittest.main()
