#!/usr/bin/python3
"""ctest fixture of the host3r_data tests: analytic shards written by the C++ tool
host3r_data_dump, and what the C++ reader and the trainer's pair sampler make of them.

usage: fixture.py TOOL DIR      (DIR is emptied first; DIR/cases.json describes the dumps)

Shards (DIR/data): 4 landscape scenes 256x192 x 5 views (forearm label on the hand's top
quarter, 2 shards) and 2 portrait scenes 192x256 x 4 views (1 shard), each with its sidecar.
"""
import json
import os
import shutil
import subprocess
import sys

# Pair cases: train::DataOptions (as YAML flow = JSON), seed, items, pairs per step, split.
CASES = {
    "full": {"data": {"resolutions": [[128, 96], [96, 128]], "crop": "full", "max_zoom": 1.3,
                      "min_covisibility": 0.3},
             "seed": 11, "count": 10, "pairs_per_step": 2, "split": "train"},
    "hand_object": {"data": {"resolutions": [[128, 96], [96, 128]], "crop": "hand-object", "crop_margin": 0.05,
                             "max_zoom": 1.5, "max_rotation_deg": 120, "rotation_bins": 4, "occlusion_bins": 2},
                    "seed": 5, "count": 8, "pairs_per_step": 2, "split": "train"},
    "validation": {"data": {"resolutions": [[128, 96], [96, 128]], "crop": "full"},
                   "seed": 2, "count": 6, "pairs_per_step": 1, "split": "validation"},
}
RNG = {"seed": 123456789012345, "stream": 7, "sub": 3, "n": 64}


def run(*args):
    r = subprocess.run([str(a) for a in args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sys.stdout.write(r.stdout)
    if r.returncode != 0:
        sys.exit("fixture.py: %s exited with %d" % (" ".join(str(a) for a in args), r.returncode))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    tool, out = sys.argv[1], sys.argv[2]
    shutil.rmtree(out, ignore_errors=True)
    data = os.path.join(out, "data")
    os.makedirs(data)
    run(tool, "write-shards", data, "land", 4, 5, 256, 192, 7, 2, "forearm")
    run(tool, "write-shards", data, "port", 2, 4, 192, 256, 8, 2)
    run(tool, "dump-scenes", data, os.path.join(out, "cpp", "scenes"))
    for name, c in CASES.items():
        yaml_path = os.path.join(out, "%s.yaml" % name)
        with open(yaml_path, "w") as f:
            json.dump(c["data"], f)
        args = [tool, "dump-pairs", data, os.path.join(out, "cpp", name), yaml_path, c["seed"], c["count"],
                c["pairs_per_step"]]
        run(*(args + (["validation"] if c["split"] == "validation" else [])))
    run(tool, "dump-rng", os.path.join(out, "cpp", "rng.json"), RNG["seed"], RNG["stream"], RNG["sub"], RNG["n"])
    with open(os.path.join(out, "cases.json"), "w") as f:
        json.dump({"pairs": CASES, "rng": RNG}, f, indent=1)
    print("fixture.py: ready in %s" % out)


if __name__ == "__main__":
    main()
