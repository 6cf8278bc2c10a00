#!/usr/bin/python3
"""One PyTorch training step of the project's tiny recipe (configs/train/host3r_tiny.yaml) on
Multi-View ObMan shards, the way DUSt3R's training code consumes them: PairDataset views,
ground truth brought into view 1's camera frame with inv(camera_pose) (DUSt3R's Regr3D), both
pair orders (data.symmetrize), the confidence-weighted loss, AdamW with the trainer's two
parameter groups, frozen prefixes and learning-rate schedule (warm-up, cosine), clipping.

The network is the project's independent PyTorch implementation of the DUSt3R architecture
(tests/tools/model_crosscheck/model_crosscheck.py), the loss its reference of train/loss.h
(train/tools/loss_reference.py), the weights the shipped host3r-tiny checkpoint.

usage: train_one_step.py --data SHARDS [--config TRAIN_YAML] [--init WEIGHTS] [--steps N]
                         [--workers N] [--threads N] [--out WEIGHTS.pt]
"""
import argparse
import json
import math
import os
import struct
import sys

import numpy as np
import torch
import yaml
from torch.utils.data import DataLoader

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "python"))
sys.path.insert(0, os.path.join(ROOT, "tests", "tools", "model_crosscheck"))
sys.path.insert(0, os.path.join(ROOT, "train", "tools"))
import host3r_data  # noqa: E402
from loss_reference import reference_loss  # noqa: E402
from model_crosscheck import Net  # noqa: E402


def load_weights(path):
    """float32 tensors of a .safetensors file, and its metadata."""
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    meta = header.pop("__metadata__", {})
    out = {}
    for name, e in header.items():
        if e["dtype"] != "F32":
            sys.exit("%s: tensor '%s' has dtype %s, expected F32" % (path, name, e["dtype"]))
        b, t = e["data_offsets"]
        out[name] = torch.from_numpy(np.frombuffer(data[8 + n + b:8 + n + t], dtype="<f4").reshape(e["shape"]).copy())
    return out, meta


def learning_rate(o, step):
    """train::learning_rate: linear warm-up from 0 over warmup_steps, then half-cosine to min_lr."""
    lr, min_lr, warmup, steps = o.get("lr", 3e-4), o.get("min_lr", 1e-6), o.get("warmup_steps", 200), o.get("steps", 4000)
    if step < warmup:
        return lr * (step + 1) / warmup
    if steps - warmup <= 0 or step >= steps:
        return min_lr
    return min_lr + 0.5 * (lr - min_lr) * (1.0 + math.cos(math.pi * (step - warmup) / (steps - warmup)))


def gt_in_view1(views):
    """DUSt3R's Regr3D: both views' pts3d (world) in the first view's camera frame."""
    in_cam1 = torch.linalg.inv(views[0]["camera_pose"].double())
    out = []
    for v in views:
        p = v["pts3d"].double()
        out.append((torch.einsum("bij,bhwj->bhwi", in_cam1[:, :3, :3], p) + in_cam1[:, None, None, :3, 3]).float())
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", required=True, help="shard folder (host3r datagen generate --out)")
    ap.add_argument("--config", default=os.path.join(ROOT, "configs", "train", "host3r_tiny.yaml"))
    ap.add_argument("--init", default=os.path.join(ROOT, "assets", "models", "host3r-tiny.safetensors"))
    ap.add_argument("--steps", type=int, default=1)
    ap.add_argument("--first-step", type=int, default=0, help="trainer step of the first batch")
    ap.add_argument("--workers", type=int, default=0, help="DataLoader worker processes")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", help="write the trained weights here (torch.save of the state dict)")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)

    with open(a.config) as f:
        cfg = yaml.safe_load(f)
    with open(os.path.join(ROOT, cfg["model"])) as f:
        model_cfg = yaml.safe_load(f)
    data, optim = cfg.get("data", {}), cfg.get("optim", {})
    symmetrize = data.get("symmetrize", True)
    batch = optim.get("batch_size", 4)
    pairs = batch // 2 if symmetrize else batch
    # Items first_step * pairs ... are the pairs `host3r train --config CONFIG` draws from that step on.
    ds = host3r_data.PairDataset.from_config(a.data, data, cfg.get("seed", 0), pairs_per_step=pairs,
                                             length=(a.first_step + a.steps) * pairs)
    sub = torch.utils.data.Subset(ds, range(a.first_step * pairs, len(ds)))
    loader = DataLoader(sub, batch_size=pairs, shuffle=False, num_workers=a.workers)

    weights, _ = load_weights(a.init)
    W, decay, no_decay = {}, [], []
    freeze = tuple(optim.get("freeze", []))
    for name, t in weights.items():
        trained = name != "mask_token" and not name.startswith(freeze)  # mask_token: unused by the forward
        t.requires_grad_(trained)
        W[name] = t
        if trained:
            (no_decay if t.dim() <= 1 else decay).append(t)
    net = Net(model_cfg, W)
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": optim.get("weight_decay", 0.05)},
                             {"params": no_decay, "weight_decay": 0.0}],
                            lr=optim.get("lr", 3e-4), betas=(optim.get("beta1", 0.9), optim.get("beta2", 0.95)),
                            eps=optim.get("eps", 1e-8))
    params = decay + no_decay
    alpha, clip = optim.get("alpha", 0.2), optim.get("clip_grad_norm", 1.0)

    def loss_of(v1, v2):
        views = [(v1, v2), (v2, v1)] if symmetrize else [(v1, v2)]
        img1 = torch.cat([x["img"] for x, _ in views])
        img2 = torch.cat([y["img"] for _, y in views])
        gts = [gt_in_view1([x, y]) for x, y in views]
        gt1, gt2 = torch.cat([g[0] for g in gts]), torch.cat([g[1] for g in gts])
        m1 = torch.cat([x["valid_mask"] for x, _ in views]).float()
        m2 = torch.cat([y["valid_mask"] for _, y in views]).float()
        _, _, _, _, (p1, c1), (p2, c2) = net.forward(img1, img2)
        return reference_loss(p1, c1, p2, c2, gt1, gt2, m1, m2, alpha)

    for step, (v1, v2) in enumerate(loader, start=a.first_step):
        for group in opt.param_groups:
            group["lr"] = learning_rate(optim, step)
        opt.zero_grad()
        loss = loss_of(v1, v2)
        if not math.isfinite(loss.item()):
            sys.exit("step %d: non-finite loss %s" % (step, loss.item()))
        loss.backward()
        norm = torch.nn.utils.clip_grad_norm_(params, clip) if clip > 0 else float("nan")
        opt.step()
        with torch.no_grad():
            after = loss_of(v1, v2).item()
        h, w = v1["true_shape"][0].tolist()
        print("step %d: %d pairs at %dx%d (scenes %s), lr %.3g, loss %.5f, grad norm %.4g, same batch after the step "
              "%.5f" % (step, v1["img"].shape[0], w, h, ", ".join(v1["label"]), opt.param_groups[0]["lr"], loss.item(),
                        float(norm), after))
    if a.out:
        torch.save({k: t.detach() for k, t in W.items()}, a.out)
        print("wrote %s" % a.out)


if __name__ == "__main__":
    main()
