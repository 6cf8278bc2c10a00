#!/usr/bin/python3
"""Writes HO3D-layout meta pickles for eval's reader tests (no downloads).

usage: make_ho3d_fixture.py SEQ_DIR
Writes SEQ_DIR/meta/0000.pkl .. 0003.pkl:
  0000: protocol 2 from Python 3 (numpy bytes via _codecs.encode), float32, objRot shape (3, 1)
  0001: protocol 4, float64 arrays, handBeta as a Python list
  0002: evaluation-split style: objRot/objTrans/handPose None, handJoints3D (1, 3)
  0003: a Python 2 pickle (SHORT_BINSTRING data, written opcode by opcode here; checked to load
        with pickle.loads(..., encoding='latin1') as the HO3D toolkit does)
The values are fixed here and restated in eval/ho3d_test.cpp.
"""
import os
import pickle
import struct
import sys

import numpy as np

CAM = np.array([[614.627, 0.0, 320.262], [0.0, 614.101, 238.469], [0.0, 0.0, 1.0]])


def meta(k):
    rot = np.array([0.1 * (k + 1), -0.2, 0.3])
    trans = np.array([0.02 * k, -0.05, -0.5 - 0.01 * k])
    return {
        "camMat": CAM,
        "objRot": rot,
        "objTrans": trans,
        "objName": "006_mustard_bottle",
        "objLabel": 5,
        "handPose": np.arange(48) * 0.01,
        "handBeta": np.linspace(-0.5, 0.4, 10),
        "handTrans": np.array([0.01, 0.02, -0.45]),
        "handJoints3D": np.arange(63).reshape(21, 3) * 0.001,
    }


def py2_array(a):
    """Opcodes a Python 2 numpy would emit for ndarray a (protocol 2, no memo)."""
    a = np.ascontiguousarray(a)
    data = a.tobytes()
    assert len(data) < 256
    out = b"cnumpy.core.multiarray\n_reconstruct\n" + b"cnumpy\nndarray\n" + b"K\x00\x85" + b"U\x01b" + b"\x87R"
    shape = b"".join(b"K" + bytes([d]) for d in a.shape)
    shape += {1: b"\x85", 2: b"\x86", 3: b"\x87"}[a.ndim]
    code = a.dtype.str[1:].encode()
    dtype = b"cnumpy\ndtype\n" + b"U" + bytes([len(code)]) + code + b"K\x00K\x01\x87R"
    dtype += b"(K\x03U\x01<NNNJ\xff\xff\xff\xffJ\xff\xff\xff\xffK\x00tb"
    return out + b"(K\x01" + shape + dtype + b"\x89U" + bytes([len(data)]) + data + b"tb"


def py2_str(s):
    b = s.encode()
    return b"U" + bytes([len(b)]) + b


def main():
    seq = sys.argv[1]
    os.makedirs(os.path.join(seq, "meta"), exist_ok=True)
    m0 = meta(0)
    m0 = {k: (v.astype(np.float32) if isinstance(v, np.ndarray) else v) for k, v in m0.items()}
    m0["objRot"] = m0["objRot"].reshape(3, 1)
    m1 = meta(1)
    m1["handBeta"] = [float(x) for x in m1["handBeta"]]
    m2 = meta(2)
    m2.update({"objRot": None, "objTrans": None, "handPose": None, "handBeta": None, "handTrans": None,
               "handJoints3D": np.array([[0.01, 0.02, -0.4]])})
    for k, (m, proto) in enumerate([(m0, 2), (m1, 4), (m2, 2)]):
        with open(os.path.join(seq, "meta", "%04d.pkl" % k), "wb") as f:
            pickle.dump(m, f, protocol=proto)
    m3 = meta(3)
    body = b"\x80\x02}(" + b"".join(py2_str(k) + py2_array(m3[k]) for k in ("camMat", "objRot", "objTrans"))
    body += py2_str("objName") + py2_str(m3["objName"]) + b"u."
    back = pickle.loads(body, encoding="latin1")
    for k in ("camMat", "objRot", "objTrans"):
        assert np.array_equal(back[k], m3[k]), k
    assert back["objName"] == m3["objName"]
    with open(os.path.join(seq, "meta", "0003.pkl"), "wb") as f:
        f.write(body)


if __name__ == "__main__":
    main()
