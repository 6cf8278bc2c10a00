#!/usr/bin/python3
"""PyTorch side of the training-step benchmark: the same model (the reference network of
tests/tools/model_crosscheck/model_crosscheck.py on bench_train's weight table), the same
batch (bench_train --dump), the same loss (train/tools/loss_reference.py), AdamW with the
same two parameter groups, gradient-norm clipping; timed like bench_train."""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "../../tests/tools/model_crosscheck"))
sys.path.insert(0, os.path.join(here, "../../train/tools"))
from model_crosscheck import Net  # noqa: E402
from loss_reference import reference_loss  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dump", required=True)
    ap.add_argument("--iters", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    meta = json.load(open(os.path.join(a.dump, "meta.json")))
    b, h, w = meta["batch"], meta["height"], meta["width"]
    load = lambda n, s: torch.from_numpy(np.fromfile(os.path.join(a.dump, n + ".bin"), dtype=np.float32).reshape(s))
    img1, img2 = load("img1", (b, 3, h, w)), load("img2", (b, 3, h, w))
    gt1, gt2 = load("gt1", (b, h, w, 3)), load("gt2", (b, h, w, 3))
    m1, m2 = load("mask1", (b, h, w)), load("mask2", (b, h, w))
    W, decay, no_decay = {}, [], []
    for name, shape in meta["table"]:
        if "norm" in name and name.endswith(".weight"):
            t = torch.ones(shape)
        elif name.endswith(".bias"):
            t = torch.zeros(shape)
        else:
            t = torch.randn(shape) * 0.02
        t.requires_grad_(name != "mask_token")
        W[name] = t
        if name != "mask_token":
            (no_decay if len(shape) <= 1 else decay).append(t)
    net = Net(meta["config"], W)
    o = meta["optim"]
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": o["weight_decay"]},
                             {"params": no_decay, "weight_decay": 0.0}],
                            lr=o["lr"], betas=(o["beta1"], o["beta2"]), eps=o["eps"])
    params = decay + no_decay
    times = []
    for it in range(a.warmup + a.iters):
        t0 = time.perf_counter()
        opt.zero_grad()
        _, _, _, _, (p1, c1), (p2, c2) = net.forward(img1, img2)
        loss = reference_loss(p1, c1, p2, c2, gt1, gt2, m1, m2, meta["alpha"])
        loss.backward()
        if o["clip_grad_norm"] > 0:
            torch.nn.utils.clip_grad_norm_(params, o["clip_grad_norm"])
        opt.step()
        if it >= a.warmup:
            times.append(time.perf_counter() - t0)
    times.sort()
    med = times[len(times) // 2]
    print(json.dumps({"impl": "torch " + torch.__version__, "size": [w, h], "batch": b, "threads": a.threads,
                      "median_step_s": med, "pairs_per_s": b / med, "step_times_s": times,
                      "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE", "(unset)")}))


if __name__ == "__main__":
    main()
