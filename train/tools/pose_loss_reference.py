#!/usr/bin/python3
"""PyTorch reference of the trainer's relative-rotation term (train/loss.h relative_rotation_loss),
written independently: per item, boolean-mask indexing of view 2's valid pixels, both point sets
centred, the Kabsch rotation from torch.linalg.svd of the 3x3 cross-covariance with the
reflection fixed by a determinant sign, and ||R - I||_F^2 summed over the items that have at
least 16 valid pixels, divided by the batch size. Gradients by torch's SVD backward.

Usage: pose_loss_reference.py IN.json OUT.json
IN: {"shape": [B, H, W], "pts2", "gt2", "mask2": flat lists}. OUT: {"loss", "grad_pts2"}.
"""
import json
import sys

import torch


def reference_loss(p, g, m):
    total = p.new_zeros(())
    for b in range(p.shape[0]):
        sel = m[b].bool()
        if int(sel.sum()) < 16:
            continue
        x = g[b][sel]
        y = p[b][sel]
        x = x - x.mean(0)
        y = y - y.mean(0)
        cov = y.T @ x  # sum y x^T: R x ~ y
        u, s, vh = torch.linalg.svd(cov)
        d = torch.sign(torch.det(u @ vh)).detach()
        fix = torch.diag(torch.stack([torch.ones((), dtype=p.dtype), torch.ones((), dtype=p.dtype), d]))
        r = u @ fix @ vh
        total = total + ((r - torch.eye(3, dtype=p.dtype)) ** 2).sum()
    return total / p.shape[0]


def main():
    with open(sys.argv[1]) as f:
        j = json.load(f)
    b, h, w = j["shape"]
    t = lambda k, s: torch.tensor(j[k], dtype=torch.float64).reshape(s)
    p = t("pts2", (b, h, w, 3)).requires_grad_()
    loss = reference_loss(p, t("gt2", (b, h, w, 3)), t("mask2", (b, h, w)))
    loss.backward()
    with open(sys.argv[2], "w") as f:
        json.dump({"loss": loss.item(), "grad_pts2": p.grad.flatten().tolist()}, f)


if __name__ == "__main__":
    main()
