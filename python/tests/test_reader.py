#!/usr/bin/python3
"""host3r_data.Shards against the C++ reader: identical arrays and attributes for every scene of
the fixture (host3r_data_dump dump-scenes), and the same errors as `host3r train`'s SceneIndex
(host3r_data_dump index) for missing, truncated, corrupt, partial and malformed shards."""
import json
import os
import shutil
import subprocess
import tempfile
import unittest

import h5py
import numpy as np

from common import require_fixture
import host3r_data
from host3r_data import ShardError, Shards

SMALL = ("K", "cam_from_world", "visibility", "pixels", "camera_params")
SPEC = ("world_from_object", "world_from_hand", "world_from_forearm", "object_from_hand", "hand_pose", "hand_shape",
        "hand_keypoints")


def cpp_index_error(folder):
    """The C++ SceneIndex's message for a folder ('' when it opens and reads every view)."""
    tool = os.environ.get("HOST3R_DATA_DUMP", "")
    if not os.access(tool, os.X_OK):
        raise RuntimeError("HOST3R_DATA_DUMP=%r is not the host3r_data_dump executable" % tool)
    r = subprocess.run([tool, "index", folder], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return "" if r.returncode == 0 else r.stderr.strip()


class ReaderTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.fixture = require_fixture()
        cls.data = os.path.join(cls.fixture, "data")
        cls.shards = Shards(cls.data)

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="host3r_data_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def copy_data(self, sidecars=True):
        d = os.path.join(self.tmp, "data")
        os.makedirs(d)
        for n in sorted(os.listdir(self.data)):
            if n.endswith(".h5") or (sidecars and n.endswith(".json")):
                shutil.copy(os.path.join(self.data, n), d)
        return d

    def test_arrays_and_attributes_equal_the_cpp_reader(self):
        cpp = os.path.join(self.fixture, "cpp", "scenes")
        n = len([x for x in os.listdir(cpp) if x.startswith("scene_")])
        self.assertEqual(len(self.shards), n)
        self.assertEqual(n, 6)
        for k, s in enumerate(self.shards):
            d = os.path.join(cpp, "scene_%d" % k)
            load = lambda name: np.load(os.path.join(d, name + ".npy"))
            with open(os.path.join(d, "attrs.json")) as f:
                attrs = json.load(f)
            self.assertEqual(os.path.basename(self.shards.paths[s.shard]), attrs["shard"])
            self.assertEqual(s.local, attrs["local"])
            for key in ("index", "seed", "attempt", "category", "object_name", "has_forearm", "grasp_valid",
                        "grasp_score", "skin_tone", "width", "height", "views"):
                got = s.num_views if key == "views" else getattr(s, key)
                self.assertEqual(got, attrs[key], "scene %d %s" % (k, key))
            rgb, depth, mask = self.shards.read_scene_images(k)
            for name, got in (("rgb", rgb), ("depth", depth), ("mask", mask)):
                ref = load(name)
                self.assertEqual(got.dtype, ref.dtype, name)
                np.testing.assert_array_equal(got, ref, "scene %d %s" % (k, name))
            for v in range(s.num_views):
                view = self.shards.read_view(k, v)
                np.testing.assert_array_equal(view["rgb"], load("rgb")[v])
                np.testing.assert_array_equal(view["depth"], load("depth")[v])
                np.testing.assert_array_equal(view["mask"], load("mask")[v])
            K = np.stack([vi.K for vi in s.views])
            cfw = np.stack([vi.cam_from_world for vi in s.views])
            vis = np.array([[vi.hand_visibility, vi.object_visibility] for vi in s.views])
            pix = np.array([[vi.hand_pixels, vi.object_pixels] for vi in s.views], dtype=np.int64)
            par = np.array([[vi.fov_deg, vi.distance_m, vi.azimuth_deg, vi.elevation_deg, vi.roll_deg]
                            for vi in s.views])
            for name, got in zip(SMALL, (K, cfw, vis, pix, par)):
                np.testing.assert_array_equal(got, load(name), "scene %d %s" % (k, name))
            for name in SPEC:
                np.testing.assert_array_equal(getattr(s, name), load(name), "scene %d %s" % (k, name))
        # The fixture's forearm relabelling reached the files: label 3 present in the landscape set.
        self.assertTrue(any((self.shards.read_images(k, 0)[2] == host3r_data.LABEL_FOREARM).any()
                            for k in range(len(self.shards))))

    def test_pointmap_is_depth_through_K(self):
        v = self.shards.read_view(0, 1)
        cam = self.shards.pointmap(0, 1, "camera")
        world = self.shards.pointmap(0, 1, "world")
        fg = v["depth"] > 0
        K = v["K"]
        uv = cam[fg] @ K.T
        ys, xs = np.nonzero(fg)
        np.testing.assert_allclose(uv[:, 0] / uv[:, 2], xs, atol=1e-9)
        np.testing.assert_allclose(uv[:, 1] / uv[:, 2], ys, atol=1e-9)
        back = world[fg] @ v["cam_from_world"][:3, :3].T + v["cam_from_world"][:3, 3]
        np.testing.assert_allclose(back, cam[fg], atol=1e-12)

    def assert_both_fail(self, folder, *phrases):
        """Python and C++ refuse the folder with messages containing every phrase."""
        with self.assertRaises(ShardError) as cm:
            s = Shards(folder)
            for k in range(len(s)):
                for v in range(s[k].num_views):
                    s.read_images(k, v)
        py = str(cm.exception)
        cpp = cpp_index_error(folder)
        for p in phrases:
            self.assertIn(p, py, "Python message: " + py)
            self.assertIn(p, cpp, "C++ message: " + cpp)
        return py

    def test_truncated_shard_with_sidecar_names_file_and_sizes(self):
        d = self.copy_data()
        path = os.path.join(d, "land_00001.h5")
        size = os.path.getsize(path)
        with open(path, "r+b") as f:
            f.truncate(size // 2)
        self.assert_both_fail(d, path, "%d bytes, but its sidecar land_00001.json records %d" % (size // 2, size))

    def test_truncated_shard_without_sidecar_names_file(self):
        d = self.copy_data(sidecars=False)
        path = os.path.join(d, "port_00000.h5")
        with open(path, "r+b") as f:
            f.truncate(os.path.getsize(path) * 2 // 3)
        py = self.assert_both_fail(d, path)
        self.assertIn("truncated", py)

    def test_corrupt_image_chunk_names_file_scene_and_view(self):
        d = self.copy_data(sidecars=False)
        path = os.path.join(d, "land_00000.h5")
        with h5py.File(path, "r") as f:
            off = f["scene_00000001/rgb"].id.get_chunk_info_by_coord((2, 0, 0, 0)).byte_offset
        with open(path, "r+b") as f:
            f.seek(off)
            f.write(b"\xff" * 64)
        py = self.assert_both_fail(d, path, "scene 1", "view 2")
        self.assertIn("rgb", py)

    def test_missing_folder_and_empty_folder(self):
        missing = os.path.join(self.tmp, "nothing")
        self.assert_both_fail(missing, "shard folder '%s' does not exist" % missing)
        empty = os.path.join(self.tmp, "empty")
        os.makedirs(empty)
        self.assert_both_fail(empty, empty + ": no shard files (*.h5)")

    def test_partial_and_wrong_version_and_bad_shape(self):
        for edit, phrase in (
                (lambda f: f.attrs.__delitem__("complete"), "shard is partial (no 'complete' attribute)"),
                (lambda f: f.attrs.__setitem__("version", np.int64(2)), "shard version 2, expected 1"),
                (lambda f: f.attrs.__setitem__("format", "other"), "not a Multi-View ObMan shard")):
            d = self.copy_data(sidecars=False)
            path = os.path.join(d, "port_00000.h5")
            with h5py.File(path, "r+") as f:
                edit(f)
            self.assert_both_fail(d, path + ": " + phrase)
            shutil.rmtree(d)
        d = self.copy_data(sidecars=False)
        path = os.path.join(d, "port_00000.h5")
        with h5py.File(path, "r+") as f:
            k = f["scene_00000001/K"][()]
            del f["scene_00000001/K"]
            f["scene_00000001/K"] = k[:3]
        self.assert_both_fail(d, path, ":/scene_00000001/K: has shape [3,3,3], expected [4,3,3]")

    def test_non_rigid_camera_is_refused(self):
        d = self.copy_data(sidecars=False)
        path = os.path.join(d, "port_00000.h5")
        with h5py.File(path, "r+") as f:
            f["scene_00000000/cam_from_world"][1, 0, 0] = 2.0
        self.assert_both_fail(d, path, "scene_00000000 view 1: cam_from_world: top-left 3x3 block must be a rotation")

    def test_a_single_file_opens(self):
        s = Shards(self.shards.paths[0])
        self.assertEqual(len(s), 2)
        np.testing.assert_array_equal(s.read_images(1, 2)[0], self.shards.read_images(1, 2)[0])


if __name__ == "__main__":
    unittest.main()
