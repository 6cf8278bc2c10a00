#!/usr/bin/python3
"""Recomputes the cases written by nn_crosscheck (C++) with PyTorch in float64 and compares
outputs and gradients: max|ours - torch| / max|torch| must be <= 1e-4 for every tensor.
Usage: nn_crosscheck.py DIR.  Exit 0 pass, 1 fail, 77 when torch is not installed (skip)."""
import json
import os
import sys

try:
    import numpy as np
    import torch
    import torch.nn.functional as F
except ImportError as e:  # pragma: no cover - environment without torch
    print(f"nn_crosscheck: SKIP, torch/numpy not available ({e})")
    sys.exit(77)

TOL = 1e-4


def load(d, t):
    a = np.fromfile(os.path.join(d, t["file"]), dtype=np.float32).reshape(t["shape"])
    return torch.from_numpy(a.astype(np.float64))


def rope2d(x, h, w, base):
    d = x.shape[-1]
    half, quarter = d // 2, d // 4
    ys = torch.arange(h, dtype=torch.float64).repeat_interleave(w)
    xs = torch.arange(w, dtype=torch.float64).repeat(h)
    inv = base ** (-torch.arange(0, half, 2, dtype=torch.float64) / half)

    def rot(t, pos):
        ang = pos[:, None] * inv[None, :]
        ang = torch.cat([ang, ang], -1)
        rotated = torch.cat([-t[..., quarter:], t[..., :quarter]], -1)
        return t * ang.cos() + rotated * ang.sin()

    return torch.cat([rot(x[..., :half], ys), rot(x[..., half:], xs)], -1)


def attention(q, k, v):
    return torch.softmax(q @ k.transpose(-1, -2) * q.shape[-1] ** -0.5, -1) @ v


def vit_block(x, p, heads, h, w):
    b, n, c = x.shape
    d = c // heads
    y = F.layer_norm(x, (c,), p[0], p[1], 1e-6)
    qkv = F.linear(y, p[2], p[3]).reshape(b, n, 3, heads, d).permute(2, 0, 3, 1, 4)
    q, k, v = rope2d(qkv[0], h, w, 100.0), rope2d(qkv[1], h, w, 100.0), qkv[2]
    a = attention(q, k, v).transpose(1, 2).reshape(b, n, c)
    x = x + F.linear(a, p[4], p[5])
    m = F.linear(F.gelu(F.linear(F.layer_norm(x, (c,), p[6], p[7], 1e-6), p[8], p[9])), p[10], p[11])
    return x + m


def apply(op, prm, xs):
    if op == "gelu":
        return F.gelu(xs[0])
    if op in ("sigmoid", "tanh", "exp", "log", "expm1"):
        return getattr(torch, op)(xs[0])
    if op == "div":
        return xs[0] / xs[1]
    if op == "norm":
        return torch.linalg.vector_norm(xs[0], dim=prm["axes"])
    if op == "max":
        return torch.amax(xs[0], dim=prm["axes"])
    if op == "matmul":
        return xs[0] @ xs[1]
    if op == "linear":
        return F.linear(xs[0], xs[1], xs[2])
    if op == "layer_norm":
        return F.layer_norm(xs[0], (xs[0].shape[-1],), xs[1], xs[2], prm["eps"])
    if op == "softmax":
        return torch.softmax(xs[0], -1)
    if op == "attention":
        return attention(*xs)
    if op == "rope2d":
        return rope2d(xs[0], prm["h"], prm["w"], prm["base"])
    if op == "conv2d":
        return F.conv2d(xs[0], xs[1], xs[2], stride=prm["stride"], padding=prm["padding"])
    if op == "conv_transpose2d":
        return F.conv_transpose2d(xs[0], xs[1], xs[2], stride=prm["stride"], padding=prm["padding"])
    if op == "upsample_bilinear":
        return F.interpolate(xs[0], size=tuple(prm["size"]), mode="bilinear", align_corners=prm["align_corners"])
    if op == "pixel_shuffle":
        return F.pixel_shuffle(xs[0], prm["r"])
    if op == "vit_block":
        return vit_block(xs[0], xs[1:], prm["heads"], prm["h"], prm["w"])
    raise ValueError(f"unknown op {op}")


def rel_err(ours, ref):
    scale = max(ref.abs().max().item(), 1e-12)
    return (ours - ref).abs().max().item() / scale


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    d = sys.argv[1]
    with open(os.path.join(d, "manifest.json")) as f:
        cases = json.load(f)
    failures = 0
    for i, c in enumerate(cases):
        xs = [load(d, t).requires_grad_(True) for t in c["inputs"]]
        y = apply(c["op"], c["params"], xs)
        r = load(d, c["r"])
        (y * r).sum().backward()
        errs = [("output", rel_err(load(d, c["output"]), y.detach()))]
        names = c.get("param_names", [])
        for j, (x, g) in enumerate(zip(xs, c["grads"])):
            label = "grad x" if j == 0 else f"grad {names[j - 1]}" if names else f"grad input {j}"
            errs.append((label, rel_err(load(d, g), x.grad)))
        worst = max(e for _, e in errs)
        status = "ok" if worst <= TOL else "FAIL"
        failures += status == "FAIL"
        detail = ", ".join(f"{k} {e:.1e}" for k, e in errs)
        print(f"[{status}] case {i} {c['op']} {json.dumps(c['params'])}: {detail}")
    print(f"nn_crosscheck: {len(cases) - failures}/{len(cases)} cases within {TOL} relative of PyTorch")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
