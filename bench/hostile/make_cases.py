#!/usr/bin/env python3
"""Writes the hostile input files of bench/hostile/run_cases.sh into a folder.

Each file is a few bytes to a few MB and declares or nests far more than it holds (the cases
of the hostile-input issue). Standard library only, plus h5py for the HDF5 cases (Debian
python3-h5py; those cases are skipped with a note when it is missing).
  make_cases.py OUT_DIR
"""
import json
import os
import struct
import sys
import zlib


def write(path, data):
    with open(path, "wb") as f:
        f.write(data)


def safetensors(header, data=b""):
    text = header if isinstance(header, bytes) else json.dumps(header).encode()
    return struct.pack("<Q", len(text)) + text + data


def deep_list(depth, leaf="1"):
    return ("[" * depth + leaf + "]" * depth).encode()


def zip_archive(entries):
    """entries: (name, stored_bytes, method, crc, stated_uncompressed_size)."""
    local, central, offset = b"", b"", 0
    for name, data, method, crc, size in entries:
        n = name.encode()
        head = struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, method, 0, 0, crc, len(data), size, len(n), 0) + n
        central += struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, method, 0, 0, crc, len(data), size,
                               len(n), 0, 0, 0, 0, 0, offset) + n
        local += head + data
        offset += len(head) + len(data)
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(entries), len(entries), len(central), offset, 0)
    return local + central + end


def npy(header_dict_text, data=b""):
    h = header_dict_text.encode()
    pad = 64 - (10 + len(h) + 1) % 64
    h = h + b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(h)) + h + data


def png_chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def exr_attr(name, kind, value):
    return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value


def torch_zip(pickle_bytes):
    entries = []
    for name, data in (("archive/data.pkl", pickle_bytes), ("archive/version", b"3\n")):
        entries.append((name, data, 0, zlib.crc32(data) & 0xFFFFFFFF, len(data)))
    return zip_archive(entries)


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    p = lambda name: os.path.join(out, name)

    # 1. Deep nesting.
    write(p("deep_shape.safetensors"),
          safetensors(b'{"t":{"dtype":"F32","shape":' + deep_list(1000000) + b',"data_offsets":[0,4]}}', b"\0" * 4))
    write(p("deep_offsets.safetensors"),
          safetensors(b'{"t":{"dtype":"F32","shape":[1],"data_offsets":' + deep_list(1000000, "0") + b'}}', b"\0" * 4))
    frame = {"id": 0, "cam_from_obj": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}
    write(p("gt_poses.json"), json.dumps({"format": "host3r.poses", "frames": [dict(frame, id=i) for i in range(3)]}).encode())
    write(p("deep_format.json"), b'{"format":' + deep_list(1000000, '"x"') + b',"frames":[]}')
    write(p("deep_matrix.json"), b'{"format":"host3r.poses","frames":[{"id":0,"cam_from_obj":' + deep_list(1000000) + b'}]}')
    write(p("huge_number.json"), b'{"format":"host3r.poses","frames":[{"id":1e400,"cam_from_obj":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}')
    # Protocol-2 pickles: 1M nested lists (EMPTY_LIST ... APPEND), a dict that contains itself.
    nested = b"\x80\x02" + b"]" * 1000000 + b"a" * 999999 + b"."
    write(p("deep_lists.pth"), torch_zip(nested))
    self_dict = b"\x80\x02}q\x00X\x01\x00\x00\x00ah\x00s."
    write(p("self_dict.pth"), torch_zip(self_dict))

    # 5. Gigabytes declared by tiny files.
    payload = bytes(((i * 2654435761) >> 30) & 3 for i in range(4096))
    deflater = zlib.compressobj(6, zlib.DEFLATED, -15)
    deflated = deflater.compress(npy("{'descr': '<f4', 'fortran_order': False, 'shape': (1024,), }", payload)) + deflater.flush()
    write(p("huge_entry.npz"), zip_archive([("a.npy", deflated, 8, 0, 0xFFFFFFF0)]))
    write(p("huge_shape.npy"), npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4611686018427387904,), }", b"\0" * 16))
    ihdr = struct.pack(">IIBBBBB", 30000, 30000, 8, 2, 0, 0, 0)
    row = zlib.compress(b"\0" + b"\x80" * (3 * 30000))
    write(p("huge.png"), b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + png_chunk(b"IDAT", row) + png_chunk(b"IEND", b""))
    header = (exr_attr("channels", "chlist", b"R\0" + struct.pack("<iBBBBii", 1, 0, 0, 0, 0, 1, 1) + b"\0") +
              exr_attr("compression", "compression", b"\0") +
              exr_attr("dataWindow", "box2i", struct.pack("<iiii", 0, 0, 32767, 32767)) +
              exr_attr("displayWindow", "box2i", struct.pack("<iiii", 0, 0, 32767, 32767)) +
              exr_attr("lineOrder", "lineOrder", b"\0") +
              exr_attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)) +
              exr_attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0)) +
              exr_attr("screenWindowWidth", "float", struct.pack("<f", 1.0)) + b"\0")
    write(p("huge.exr"), b"\x76\x2f\x31\x01" + struct.pack("<I", 2) + header + struct.pack("<Q", 0) * 16)
    write(p("chunk.glb"), b"glTF" + struct.pack("<III", 2, 24, 0xFFFFFFF0) + b"JSON" + struct.pack("<I", 0))
    write(p("many.stl"), b"x" * 80 + struct.pack("<I", 1000000000) + b"\0" * 50)
    write(p("many.ply"), b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
          b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" +
          b"\0" * 64)
    write(p("hand_1e12.txt"), b"host3r_hand 1\nname h\nvertices 1000000000000\n0 0 0\n")
    # A model file whose config metadata asks for a network its tensors cannot fill.
    config = open(os.path.join(os.path.dirname(__file__), "../../configs/model/host3r_tiny.yaml")).read()
    big = config.replace("enc_dim: 128", "enc_dim: 4096")
    write(p("config_only.safetensors"),
          safetensors({"__metadata__": {"host3r.model_config": big}, "mask_token": {"dtype": "F32", "shape": [1],
                                                                                    "data_offsets": [0, 4]}}, b"\0" * 4))

    # 7. HDF5 shapes the file never stores.
    try:
        import h5py
    except ImportError:
        print("make_cases.py: h5py missing (apt install python3-h5py): HDF5 cases skipped", file=sys.stderr)
        return
    with h5py.File(p("overflow.h5"), "w") as f:
        f.create_dataset("x", shape=(2**32, 2**32, 16), dtype="f4", chunks=(1, 1, 16))
    with h5py.File(p("unallocated.h5"), "w") as f:
        f.create_dataset("x", shape=(2**28,), dtype="f8", chunks=(2**16,))


if __name__ == "__main__":
    main()
