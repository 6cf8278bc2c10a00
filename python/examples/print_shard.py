#!/usr/bin/python3
"""Prints what a Multi-View ObMan shard (or a folder of them) holds: the file attributes, and
per scene its object, hand and views (intrinsics, camera, visibility, labels, depth range).

usage: print_shard.py SHARD.h5|FOLDER [--scene N] [--views]
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
import host3r_data  # noqa: E402

LABELS = ("background", "hand", "object", "forearm")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path", help="a shard file or a shard folder")
    ap.add_argument("--scene", type=int, help="only this scene (position in the listing)")
    ap.add_argument("--views", action="store_true", help="also read every view's pixels (labels, depth range)")
    a = ap.parse_args()
    try:
        shards = host3r_data.Shards(a.path)
    except host3r_data.ShardError as e:
        sys.exit("print_shard.py: %s" % e)
    for path, attrs in zip(shards.paths, shards.shard_attrs):
        print("%s: shard %d, scenes %d..%d, %d bytes, config %s" % (
            path, attrs["shard"], attrs["first_scene"], attrs["first_scene"] + attrs["num_scenes"] - 1,
            attrs["bytes"], attrs["config_hash"]))
    print("%d scenes, %d views" % (len(shards), shards.num_views))
    for k, s in enumerate(shards):
        if a.scene is not None and k != a.scene:
            continue
        obj = "%s grasp of %s" % (s.category, s.object_name) if s.category else "grasp of %s" % s.object_name
        print("scene %d (%s, index %d): %s, %d views %dx%d, forearm %s, grasp valid %s score %.3f, skin %.2f"
              % (k, s.group, s.index, obj, s.num_views, s.width, s.height, "yes" if s.has_forearm else "no",
                 "yes" if s.grasp_valid else "no", s.grasp_score, s.skin_tone))
        t = s.world_from_object[:3, 3]
        print("  world_from_object t = (%.3f, %.3f, %.3f) m; hand shape %d coefficients, %d keypoints"
              % (t[0], t[1], t[2], s.hand_shape.size, s.hand_keypoints.shape[0]))
        for v, info in enumerate(s.views):
            c = info.world_from_cam[:3, 3]
            line = ("  view %d: fx %.1f fy %.1f cx %.1f cy %.1f; centre (%.3f, %.3f, %.3f) m, distance %.3f m, "
                    "fov %.1f deg; visibility hand %.2f object %.2f; pixels hand %d object %d"
                    % (v, info.K[0, 0], info.K[1, 1], info.K[0, 2], info.K[1, 2], c[0], c[1], c[2], info.distance_m,
                       info.fov_deg, info.hand_visibility, info.object_visibility, info.hand_pixels,
                       info.object_pixels))
            print(line)
            if a.views:
                _, depth, mask = shards.read_images(k, v)
                counts = np.bincount(mask.reshape(-1), minlength=len(LABELS))
                fg = depth[depth > 0]
                labels = ", ".join("%s %d" % (LABELS[i] if i < len(LABELS) else "label %d" % i, n)
                                   for i, n in enumerate(counts) if n)
                rng = "%.3f..%.3f m" % (fg.min(), fg.max()) if fg.size else "empty"
                print("    labels: %s; depth %s" % (labels, rng))


if __name__ == "__main__":
    main()
