"""host3r_data: Multi-View ObMan shards (host3r datagen) from Python and PyTorch.

    import host3r_data
    shards = host3r_data.Shards("out/mv_obman")          # scenes, views, K, poses, images
    ds = host3r_data.PairDataset("out/mv_obman", size=(512, 384), crop="hand_object", seed=1)
    view1, view2 = ds[0]                                # DUSt3R training views

Dependencies: numpy and h5py (Shards), PyTorch (PairDataset, imported on first use), all
Debian packages (python3-numpy, python3-h5py, python3-torch). Layout of the files:
datagen/mv_shard.h; sampling: train/pair_data.h; the README's "Using the data from PyTorch".
"""
from .pairs import DataOptions, Pair, PairSampler, training_pair, validation_pair
from .rng import Rng
from .shards import (LABEL_BACKGROUND, LABEL_FOREARM, LABEL_HAND, LABEL_OBJECT, SceneInfo, ShardError, Shards,
                     ViewInfo, depth_to_points)

__all__ = ["Shards", "SceneInfo", "ViewInfo", "ShardError", "PairDataset", "PairSampler", "Pair", "DataOptions",
           "Rng", "training_pair", "validation_pair", "depth_to_points", "LABEL_BACKGROUND", "LABEL_HAND",
           "LABEL_OBJECT", "LABEL_FOREARM"]


def __getattr__(name):
    # PairDataset imports torch: only when asked for, so the reader works without it.
    if name == "PairDataset":
        from .dataset import PairDataset
        return PairDataset
    raise AttributeError("module 'host3r_data' has no attribute %r" % name)
