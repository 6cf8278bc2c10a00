#!/usr/bin/python3
"""PyTorch reference of the trainer's loss (train/loss.h), written the way DUSt3R's Regr3D +
ConfLoss computes it: boolean-mask indexing of the valid pixels, per-sample 'avg_dis'
normalisation over both views, Euclidean regression, conf * l - alpha * log(conf) averaged
over each view's valid pixels of the batch, the two views summed.

Usage: loss_reference.py IN.json OUT.json
IN: {"shape": [B, H, W], "alpha": a, "pts1", "conf1", "pts2", "conf2", "gt1", "gt2",
     "mask1", "mask2": flat lists}. OUT: {"loss", "grad_pts1", "grad_conf1", "grad_pts2", "grad_conf2"}.
"""
import json
import sys

import torch


def reference_loss(p1, c1, p2, c2, g1, g2, m1, m2, alpha):
    def avg_dis(a, b):
        d = (a.norm(dim=-1) * m1).sum((1, 2)) + (b.norm(dim=-1) * m2).sum((1, 2))
        n = (m1.sum((1, 2)) + m2.sum((1, 2))).clamp(min=1)
        return (d / n).clamp(min=1e-8)

    zp = avg_dis(p1 * m1[..., None], p2 * m2[..., None])[:, None, None, None]
    zg = avg_dis(g1, g2)[:, None, None, None]
    b1, b2 = m1.bool(), m2.bool()
    l1 = ((p1 / zp)[b1] - (g1 / zg)[b1]).norm(dim=-1)
    l2 = ((p2 / zp)[b2] - (g2 / zg)[b2]).norm(dim=-1)
    t1 = (c1[b1] * l1 - alpha * torch.log(c1[b1])).mean()
    t2 = (c2[b2] * l2 - alpha * torch.log(c2[b2])).mean()
    return t1 + t2


def main():
    with open(sys.argv[1]) as f:
        j = json.load(f)
    b, h, w = j["shape"]
    t = lambda k, s: torch.tensor(j[k], dtype=torch.float64).reshape(s)
    p1 = t("pts1", (b, h, w, 3)).requires_grad_()
    p2 = t("pts2", (b, h, w, 3)).requires_grad_()
    c1 = t("conf1", (b, h, w)).requires_grad_()
    c2 = t("conf2", (b, h, w)).requires_grad_()
    loss = reference_loss(p1, c1, p2, c2, t("gt1", (b, h, w, 3)), t("gt2", (b, h, w, 3)), t("mask1", (b, h, w)),
                          t("mask2", (b, h, w)), j["alpha"])
    loss.backward()
    out = {"loss": loss.item()}
    for name, x in (("pts1", p1), ("conf1", c1), ("pts2", p2), ("conf2", c2)):
        out["grad_" + name] = x.grad.flatten().tolist()
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
