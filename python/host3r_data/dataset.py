"""PairDataset: Multi-View ObMan pairs for PyTorch, in the view format of the official DUSt3R
training code (dust3r/datasets/base/base_stereo_view_dataset.py), sampled as `host3r train`.

Each item is [view1, view2]; each view a dict:
  img                 torch float32 [3, H, W], RGB normalised to [-1, 1] ((x / 255 - 0.5) / 0.5)
  depthmap            float32 [H, W] metres along the optical axis, 0 where not valid
  camera_pose         float32 [4, 4] world_from_cam (the inverse of the shards' cam_from_world)
  camera_intrinsics   float32 [3, 3] K of the cropped image (pixel centres at integer (u, v))
  true_shape          int32 [2] = (H, W)
  pts3d               float32 [H, W, 3] world frame of the scene (the shards' world, metres),
                      0 where not valid
  valid_mask          bool [H, W]: hand (1) or object (2) pixel with positive depth
  labels              uint8 [H, W] mask labels (0 bg, 1 hand, 2 object, 3 forearm)
  crop_scale          float64: the scale s of the crop (see below)
  dataset             "MvObMan";  label: "<shard file>:<scene group>";  instance: "view_<k>"
  idx                 (item index, view index in the scene)
pts3d are the trainer's ground truth: DUSt3R's loss expresses both views in view 1's camera
frame (inv(view1 camera_pose) @ pts3d), which gives exactly the C++ trainer's pts1 / pts2.
Each pts3d point is the back-projection of the nearest source pixel (as in the C++ trainer), so
it projects with camera_intrinsics within 0.5 * max(crop_scale, 1) pixels of its target pixel
(0.5 px when the crop scales the image down); recomputing points from depthmap and
camera_intrinsics instead gives the pixel-centre version of them.

Determinism: item i is a pure function of (seed, i) and the shards. split="train": item i is
pair g = i mod pairs_per_step of training step i // pairs_per_step of `host3r train` with the
same seed and data options, where pairs_per_step = (optim.batch_size / 2 with data.symmetrize,
else batch_size) x optim.accumulation x processes. All pairs of a step share one resolution:
batch with batch_size = pairs_per_step and shuffle=False when there are several resolutions.
split="validation": item i is the trainer's held-out pair i (run.val_seed as seed; no
augmentation). Safe with DataLoader workers: every process opens its own h5py handles.
"""
import os

import numpy as np

try:
    import torch
    from torch.utils.data import Dataset
except ImportError as e:
    raise ImportError("host3r_data.PairDataset needs PyTorch (Debian: apt-get install python3-torch; "
                      "scripts/setup installs it): %s" % e) from e

from .pairs import DataOptions, PairSampler, training_pair, validation_pair
from .shards import Shards, invert_rigid, transform_points

DATASET_NAME = "MvObMan"


class PairDataset(Dataset):
    """Pairs of Multi-View ObMan shards for DUSt3R-style training.

    root: a shard folder (or its parent holding shards/), as `host3r train --data`.
    size: (width, height) or a list of them (data.resolutions); multiples of 16.
    crop: "hand_object" (crop centred on the principal point, zoomed to the hand-object) or
          "image" (random rescale and crop position); "hand-object" and "full" also accepted.
    seed: the trainer's seed (or run.val_seed for split="validation").
    length: the number of items (default: the candidate pairs of the first resolution).
    options: other train::DataOptions keys (max_zoom, min_covisibility, rotation_bins, ...).
    """

    def __init__(self, root, size=(512, 384), crop="hand_object", seed=0, length=None, split="train",
                 pairs_per_step=1, **options):
        if split not in ("train", "validation"):
            raise ValueError("split: expected 'train' or 'validation', got %r" % (split,))
        if pairs_per_step < 1:
            raise ValueError("pairs_per_step must be >= 1, got %r" % (pairs_per_step,))
        sizes = [size] if len(size) == 2 and all(isinstance(x, (int, np.integer)) for x in size) else list(size)
        o = DataOptions(resolutions=sizes, crop=crop, **options)
        o.check()
        self.shards = root if isinstance(root, Shards) else Shards(root)
        self.sampler = PairSampler(self.shards, o)
        self.options = o
        self.seed = int(seed)
        self.split = split
        self.pairs_per_step = int(pairs_per_step)
        self.length = int(length) if length is not None else max(1, self.sampler.num_candidates(0))

    @classmethod
    def from_config(cls, root, data, seed, **kw):
        """From the `data:` mapping of a configs/train/*.yaml file (DataOptions.from_config)."""
        o = DataOptions.from_config(data)
        extra = {k: getattr(o, k) for k in o.__dataclass_fields__ if k not in ("resolutions", "crop")}
        return cls(root, size=o.resolutions, crop=o.crop, seed=seed, **extra, **kw)

    def __len__(self):
        return self.length

    def pair(self, index):
        """The sampled host3r_data.pairs.Pair of item `index` (no conversion)."""
        if not 0 <= index < self.length:
            raise IndexError("PairDataset: index %d out of range [0, %d)" % (index, self.length))
        if self.split == "validation":
            return validation_pair(self.sampler, self.seed, index)
        return training_pair(self.sampler, self.seed, index // self.pairs_per_step, index % self.pairs_per_step)

    def __getitem__(self, index):
        p = self.pair(index)
        scene = self.shards.scenes[p.shards_scene]
        label = "%s:%s" % (os.path.basename(self.shards.paths[scene.shard]), scene.group)
        out = []
        for k, (aug, cfw) in enumerate(((p.view1, p.cam_from_world[0]), (p.view2, p.cam_from_world[1]))):
            world_from_cam = invert_rigid(cfw)
            pts = transform_points(world_from_cam, aug.points)
            pts[~aug.valid] = 0.0
            out.append({
                "img": torch.from_numpy(np.ascontiguousarray(aug.rgb)),
                "depthmap": aug.depth,
                "camera_pose": world_from_cam.astype(np.float32),
                "camera_intrinsics": aug.K.astype(np.float32),
                "true_shape": np.array([aug.height, aug.width], dtype=np.int32),
                "pts3d": pts.astype(np.float32),
                "valid_mask": aug.valid.copy(),
                "labels": aug.labels.copy(),
                "crop_scale": np.float64(aug.draw.scale),
                "dataset": DATASET_NAME,
                "label": label,
                "instance": "view_%02d" % p.views[k],
                "idx": (index, p.views[k]),
            })
        return out
