#!/usr/bin/python3
"""PyTorch side of the pointmap-network benchmark: the reference implementation of
tests/tools/model_crosscheck/model_crosscheck.py in float32 on the weight table written by
bench_nn_model --table-out; same modes, fields and timing as bench_nn_model."""
import argparse
import json
import os
import resource
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../tests/tools/model_crosscheck"))
from model_crosscheck import Net  # noqa: E402


def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--table", required=True)
    ap.add_argument("--mode", default="forward")
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--height", type=int, default=384)
    ap.add_argument("--batch", type=int, default=1)
    ap.add_argument("--iters", type=int, default=3)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--profile", type=int, default=0,
                    help="1: after the timed passes, one more forward under torch.autograd.profiler; "
                         "its operators by self CPU time to stderr")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    spec = json.load(open(a.table))
    cfg = spec["config"]
    W = {}
    for name, shape in spec["table"]:
        if "norm" in name and name.endswith(".weight"):
            t = torch.ones(shape)
        elif name.endswith(".bias"):
            t = torch.zeros(shape)
        else:
            t = torch.randn(shape) * 0.02
        W[name] = t.requires_grad_(a.mode == "train")
    net = Net(cfg, W)
    img1 = torch.rand(a.batch, 3, a.height, a.width) * 2 - 1
    img2 = torch.rand(a.batch, 3, a.height, a.width) * 2 - 1
    gt1 = torch.randn(a.batch, a.height, a.width, 3)
    gt2 = torch.randn(a.batch, a.height, a.width, 3)
    opt = torch.optim.AdamW(list(W.values()), lr=1e-4, betas=(0.9, 0.95), weight_decay=0.05) if a.mode == "train" else None
    setup = peak_mb()
    times = []
    for it in range(a.warmup + a.iters):
        t0 = time.perf_counter()
        if a.mode == "forward":
            with torch.no_grad():
                net.forward(img1, img2)
        else:
            _, _, _, _, (p1, c1), (p2, c2) = net.forward(img1, img2)
            loss = sum(((c * (p - g).norm(dim=-1)) - 0.2 * c.log()).mean() for p, c, g in ((p1, c1, gt1), (p2, c2, gt2)))
            opt.zero_grad()
            loss.backward()
            opt.step()
        if it >= a.warmup:
            times.append(time.perf_counter() - t0)
    times.sort()
    if a.profile and a.mode == "forward":
        with torch.no_grad(), torch.autograd.profiler.profile() as prof:
            net.forward(img1, img2)
        print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=20), file=sys.stderr)
    print(json.dumps({"impl": "torch " + torch.__version__, "mode": a.mode, "size": [a.width, a.height],
                      "batch": a.batch, "threads": a.threads, "median_s": times[len(times) // 2], "times_s": times,
                      "peak_rss_mb": peak_mb(), "peak_over_setup_mb": peak_mb() - setup,
                      "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE", "(unset)")}))


if __name__ == "__main__":
    main()
