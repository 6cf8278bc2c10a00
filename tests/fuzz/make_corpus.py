#!/usr/bin/python3
"""Writes the seed corpus of the fuzz targets: tests/fuzz/corpus/<target>/ (checked in).

Per target a few valid small files (the fuzzer mutates from them) and the hostile inputs of
the hostile-input issue in small form (deep nesting of 2,000 levels instead of 1M, sizes that
lie). Debian's interpreter: numpy, h5py and torch make the valid HDF5 / .pth / .npz seeds, and
OpenImageIO's oiiotool (openimageio-tools) the EXR seed.
  tests/fuzz/make_corpus.py [CORPUS_DIR]
"""
import io
import json
import os
import pickle
import struct
import subprocess
import sys
import tempfile
import zlib

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "../../bench/hostile"))
import make_cases as hostile  # noqa: E402  (the hostile-input writers)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "corpus")

    def put(target, name, data):
        os.makedirs(os.path.join(root, target), exist_ok=True)
        with open(os.path.join(root, target, name), "wb") as f:
            f.write(data)

    import numpy as np

    # safetensors
    t = np.arange(6, dtype=np.float32).tobytes()
    put("safetensors", "valid", hostile.safetensors(
        {"__metadata__": {"format": "pt"}, "a": {"dtype": "F32", "shape": [2, 3], "data_offsets": [0, 24]},
         "b": {"dtype": "BF16", "shape": [2], "data_offsets": [24, 28]}}, t + b"\x80\x3f\x00\x40"))
    put("safetensors", "deep_shape", hostile.safetensors(
        b'{"t":{"dtype":"F32","shape":' + hostile.deep_list(2000) + b',"data_offsets":[0,4]}}', b"\0" * 4))
    put("safetensors", "offsets_past_end", hostile.safetensors(
        {"t": {"dtype": "F32", "shape": [1 << 40], "data_offsets": [0, 4 << 40]}}, b"\0" * 4))

    # pickle (raw) and torch zip
    put("pickle", "dict", pickle.dumps({"a": [1, 2.5, "x"], "b": (None, True), "c": {"d": b"bytes"}}, protocol=2))
    put("pickle", "ndarray", pickle.dumps(np.arange(4, dtype=np.float64).reshape(2, 2), protocol=2))
    put("pickle", "deep_lists", b"\x80\x02" + b"]" * 2000 + b"a" * 1999 + b".")
    put("pickle", "self_dict", b"\x80\x02}q\x00X\x01\x00\x00\x00ah\x00s.")
    import torch
    buf = io.BytesIO()
    torch.save({"model": {"w": torch.arange(6, dtype=torch.float32).reshape(2, 3), "b": torch.zeros(3).half()}}, buf)
    put("torch", "state_dict", buf.getvalue())
    buf = io.BytesIO()
    torch.save({"t": torch.arange(12, dtype=torch.float32).reshape(3, 4).t()}, buf)
    put("torch", "strided", buf.getvalue())
    put("torch", "deep_lists", hostile.torch_zip(b"\x80\x02" + b"]" * 2000 + b"a" * 1999 + b"."))

    # npy / npz
    with io.BytesIO() as b:
        np.save(b, np.arange(12, dtype=np.int16).reshape(3, 4))
        put("npy", "valid", b.getvalue())
    with io.BytesIO() as b:
        np.save(b, np.asfortranarray(np.arange(6, dtype=">f8").reshape(2, 3)))
        put("npy", "fortran_big_endian", b.getvalue())
    put("npy", "huge_shape", hostile.npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4611686018427387904,), }",
                                         b"\0" * 16))
    with io.BytesIO() as b:
        np.savez_compressed(b, a=np.arange(100, dtype=np.float32), b=np.ones((2, 2), dtype=np.uint8))
        put("npz", "compressed", b.getvalue())
    with io.BytesIO() as b:
        np.savez(b, a=np.arange(5, dtype=np.int64))
        put("npz", "stored", b.getvalue())
    deflater = zlib.compressobj(6, zlib.DEFLATED, -15)
    payload = hostile.npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }", b"\0" * 16)
    deflated = deflater.compress(payload) + deflater.flush()
    put("npz", "stated_4GB", hostile.zip_archive([("a.npy", deflated, 8, zlib.crc32(payload), 0xFFFFFFF0)]))

    # poses JSON
    frame = {"id": 0, "cam_from_obj": [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]]}
    put("poses_json", "valid", json.dumps({"format": "host3r.poses", "convention": "opencv",
                                           "frames": [frame, dict(frame, id=3)]}).encode())
    put("poses_json", "deep", b'{"format":"host3r.poses","frames":[{"id":0,"cam_from_obj":' + hostile.deep_list(2000) + b'}]}')
    put("poses_json", "number_1e400", b'{"frames":[{"id":1e400,"cam_from_obj":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}')

    # config YAML
    put("config", "valid", b"name: x\ncount: 3\nseed: 5\nflag: true\nscale: 0.5\nvalues: [1, 2.5]\nrange: [2, 9]\n"
                           b"focal: 500\nkind: b\ninner: {x: 2, size: [8, 6]}\nlist:\n  - {x: 1}\n  - {size: [1, 2]}\n"
                           b"weights: {a: 1, b: 2}\nsizes: [[1, 2], [3, 4]]\n")
    put("config", "bad_values", b"count: 1e400\nkind: c\ninner: {x: -1}\nunknown_key: 1\n")
    put("config", "deep", b"values: " + b"[" * 2000 + b"]" * 2000 + b"\n")
    put("config", "anchors", b"a: &a [1, 2]\nvalues: *a\nlist: [*a, *a]\n")

    # HDF5
    import h5py
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "x.h5")
        with h5py.File(path, "w") as f:
            g = f.create_group("scene_00000000")
            g.attrs["width"] = 4
            g.attrs["name"] = "s"
            g.create_dataset("rgb", data=np.zeros((1, 3, 4, 3), np.uint8), chunks=(1, 3, 4, 3), compression="gzip")
            g.create_dataset("K", data=np.eye(3)[None])
            f.attrs["format"] = "host3r.mv_obman"
        put("hdf5", "shard_like", open(path, "rb").read())
        with h5py.File(path, "w") as f:
            f.create_dataset("x", shape=(2**32, 2**32, 16), dtype="f4", chunks=(1, 1, 16))
        put("hdf5", "overflow_shape", open(path, "rb").read())
        with h5py.File(path, "w") as f:
            f.create_dataset("x", shape=(2**28,), dtype="f8", chunks=(2**16,))
        put("hdf5", "unallocated", open(path, "rb").read())

        # Multi-View ObMan shards (datagen/mv_shard.h's layout), as the trainer reads them: a
        # valid two-scene shard, then the hostile-input issue's shard cases in small form.
        def shard(name, views=2, width=8, height=6, cam=None, scene_attrs=None, complete=True):
            rng = np.random.default_rng(7)
            with h5py.File(path, "w") as f:
                f.attrs["format"] = "host3r.mv_obman"
                for k, v in (("version", 1), ("shard", 0), ("first_scene", 0), ("num_scenes", 2)):
                    f.attrs[k] = np.int64(v)
                f.attrs["config_hash"] = "0123456789abcdef"
                for i in range(2):
                    g = f.create_group("scene_%08d" % i)
                    attrs = {"index": i, "seed": 1, "attempt": 0, "has_forearm": i, "grasp_valid": 1,
                             "views": views, "width": width, "height": height}
                    attrs.update(scene_attrs or {})
                    for k, value in attrs.items():
                        g.attrs[k] = np.int64(value)
                    g.attrs["category"] = "box"
                    g.attrs["object_name"] = "box_%d" % i
                    g.attrs["grasp_score"] = 0.5
                    g.attrs["skin_tone"] = 0.3
                    v, h, w = views, height, width
                    img = dict(compression="gzip", shuffle=True)  # one view per chunk, as the writer stores them
                    g.create_dataset("rgb", data=rng.integers(0, 255, (v, h, w, 3), dtype=np.uint8),
                                     **dict(img, chunks=(1, h, w, 3)))
                    g.create_dataset("depth", data=rng.uniform(0.3, 0.5, (v, h, w)).astype(np.float32),
                                     **dict(img, chunks=(1, h, w)))
                    g.create_dataset("mask", data=rng.integers(0, 4, (v, h, w), dtype=np.uint8),
                                     **dict(img, chunks=(1, h, w)))
                    K = np.array([[10.0, 0, 4], [0, 10.0, 3], [0, 0, 1]])
                    g.create_dataset("K", data=np.repeat(K[None], v, 0))
                    T = np.eye(4)
                    T[2, 3] = 0.4
                    g.create_dataset("cam_from_world", data=np.repeat((T if cam is None else cam)[None], v, 0))
                    g.create_dataset("visibility", data=np.full((v, 2), 0.5))
                    g.create_dataset("pixels", data=np.full((v, 2), 10, np.int64))
                    g.create_dataset("camera_params", data=np.tile([60.0, 0.4, 0, 0, 0], (v, 1)))
                    for m in ("world_from_object", "world_from_hand", "world_from_forearm", "object_from_hand"):
                        g.create_dataset(m, data=np.eye(4))
                    g.create_dataset("hand_pose", data=np.zeros(48))
                    g.create_dataset("hand_shape", data=np.zeros(10))
                    g.create_dataset("hand_keypoints", data=rng.uniform(-0.05, 0.05, (21, 3)))
                if complete:
                    f.attrs["complete"] = np.int64(1)
            put("shard", name, open(path, "rb").read())
        shard("valid")
        shard("partial", complete=False)
        nan = np.eye(4)
        nan[0, 0] = np.nan
        shard("nan_cam_from_world", cam=nan)
        shard("huge_size_attrs", scene_attrs={"width": 100000, "height": 100000})
        shard("views_beyond_data", scene_attrs={"views": 5})

        # EXR through OpenImageIO's tool (a real file to mutate from)
        exr = os.path.join(tmp, "x.exr")
        subprocess.run(["oiiotool", "--create", "4x3", "1", "-d", "half", "-o", exr], check=True)
        put("exr", "valid", open(exr, "rb").read())

    # PNG
    ihdr = struct.pack(">IIBBBBB", 4, 3, 8, 2, 0, 0, 0)
    rows = zlib.compress(b"".join(b"\0" + bytes(range(12)) for _ in range(3)))
    put("image", "valid", b"\x89PNG\r\n\x1a\n" + hostile.png_chunk(b"IHDR", ihdr) + hostile.png_chunk(b"IDAT", rows) +
        hostile.png_chunk(b"IEND", b""))
    ihdr = struct.pack(">IIBBBBB", 30000, 30000, 8, 2, 0, 0, 0)
    put("image", "huge_header", b"\x89PNG\r\n\x1a\n" + hostile.png_chunk(b"IHDR", ihdr) +
        hostile.png_chunk(b"IDAT", zlib.compress(b"\0" * 100)) + hostile.png_chunk(b"IEND", b""))
    header = (hostile.exr_attr("channels", "chlist", b"R\0" + struct.pack("<iBBBBii", 1, 0, 0, 0, 0, 1, 1) + b"\0") +
              hostile.exr_attr("compression", "compression", b"\0") +
              hostile.exr_attr("dataWindow", "box2i", struct.pack("<iiii", 0, 0, 32767, 32767)) +
              hostile.exr_attr("displayWindow", "box2i", struct.pack("<iiii", 0, 0, 32767, 32767)) +
              hostile.exr_attr("lineOrder", "lineOrder", b"\0") +
              hostile.exr_attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)) +
              hostile.exr_attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0)) +
              hostile.exr_attr("screenWindowWidth", "float", struct.pack("<f", 1.0)) + b"\0")
    put("exr", "huge_window", b"\x76\x2f\x31\x01" + struct.pack("<I", 2) + header + struct.pack("<Q", 0) * 16)

    # Meshes: first byte = extension index (.obj .ply .stl .glb .off)
    put("mesh", "obj", b"\0v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    put("mesh", "ply_ascii", b"\1ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                             b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    tri = struct.pack("<12f", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0) + b"\0\0"
    put("mesh", "stl_binary", b"\2" + b"x" * 80 + struct.pack("<I", 1) + tri)
    put("mesh", "stl_ascii", b"\2solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                             b"endloop\nendfacet\nendsolid t\n")
    put("mesh", "glb_chunk_4GB", b"\3glTF" + struct.pack("<III", 2, 24, 0xFFFFFFF0) + b"JSON" + struct.pack("<I", 0))
    put("mesh", "off", b"\4OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    put("mesh", "ply_1e12", b"\1ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                            b"property float x\nproperty float y\nproperty float z\nend_header\n" + b"\0" * 24)
    # CI's fuzzing found it: assimp reads the magic in any case and looped on a header with no end.
    put("mesh", "ply_magic_case_hang", b"\1pLy\nformat ascii 1.\r`len0\nelement vertex 3\nprop")
    # CI's fuzzing found it: OFF text in a .glb; the glTF importer declines it, assimp's content
    # detection hands it to the OFF reader, which crashed on the garbled face line.
    put("mesh", "glb_off_crash", b"\3OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n" + b"\xff" * 16 + b"3 0 13 1 0\n0 \n 020 \n")
    # Found next by the CI-mode run here: a glTF header declaring 8 bytes in all hid its 4 GB JSON
    # chunk from the check.
    put("mesh", "glb_short_length_oom", b"\3glTF" + struct.pack("<III", 2, 8, 0xFFFFFFF0) + b"JSON" + struct.pack("<I", 0))
    # CI's fuzzing found it: 10^12 vertices whose property lines are garbled, so no property is
    # declared and each vertex takes no bytes; assimp walked the count.
    put("mesh", "ply_no_properties_hang", b"\1ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                                          b"prope\1\0rty float x\npropert\x81 float y\npropUrty float z\nend_header\n"
                                          + b"\0" * 24)


if __name__ == "__main__":
    main()
