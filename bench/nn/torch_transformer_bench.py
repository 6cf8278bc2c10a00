#!/usr/bin/python3
"""PyTorch side of the transformer benchmark: the same stack of DUSt3R-like ViT encoder blocks
(pre-norm, fused qkv, RoPE2D on q/k, exact GELU MLP, eps 1e-6) timed for a no-grad forward and
for forward + backward + AdamW, printing the same JSON fields as bench_nn_transformer.
Run by run_transformer_bench.sh with OMP_WAIT_POLICY=passive and malloc tunables set."""
import argparse
import json
import os
import resource
import time

import torch
import torch.nn.functional as F


def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1048576.0


class Rope2d:
    def __init__(self, h, w, dim, base=100.0):
        half = dim // 2
        inv = base ** (-torch.arange(0, half, 2, dtype=torch.float64) / half)
        ys = torch.arange(h, dtype=torch.float64).repeat_interleave(w)
        xs = torch.arange(w, dtype=torch.float64).repeat(h)
        self.half, self.quarter = half, half // 2
        self.tables = []
        for p in (ys, xs):
            ang = p[:, None] * inv[None, :]
            ang = torch.cat([ang, ang], -1)
            self.tables.append((ang.cos().float(), ang.sin().float()))

    def __call__(self, t):
        out = []
        for i, (cos, sin) in enumerate(self.tables):
            part = t[..., i * self.half:(i + 1) * self.half]
            rot = torch.cat([-part[..., self.quarter:], part[..., :self.quarter]], -1)
            out.append(part * cos + rot * sin)
        return torch.cat(out, -1)


class Block(torch.nn.Module):
    def __init__(self, dim, heads):
        super().__init__()
        self.heads = heads
        self.norm1 = torch.nn.LayerNorm(dim, eps=1e-6)
        self.qkv = torch.nn.Linear(dim, 3 * dim)
        self.proj = torch.nn.Linear(dim, dim)
        self.norm2 = torch.nn.LayerNorm(dim, eps=1e-6)
        self.fc1 = torch.nn.Linear(dim, 4 * dim)
        self.fc2 = torch.nn.Linear(4 * dim, dim)

    def forward(self, x, rope):
        b, n, c = x.shape
        d = c // self.heads
        qkv = self.qkv(self.norm1(x)).reshape(b, n, 3, self.heads, d).permute(2, 0, 3, 1, 4)
        q, k, v = rope(qkv[0]), rope(qkv[1]), qkv[2]
        a = torch.softmax(q @ k.transpose(-1, -2) * d ** -0.5, -1) @ v
        x = x + self.proj(a.transpose(1, 2).reshape(b, n, c))
        return x + self.fc2(F.gelu(self.fc1(self.norm2(x))))


def main():
    ap = argparse.ArgumentParser()
    for name, default in [("depth", 4), ("dim", 384), ("heads", 6), ("tokens", 196), ("batch", 4),
                          ("iters", 10), ("warmup", 2), ("threads", os.cpu_count())]:
        ap.add_argument(f"--{name}", type=int, default=default)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(1)
    side = int(round(a.tokens ** 0.5))
    h, w = (side, side) if side * side == a.tokens else (1, a.tokens)
    rope = Rope2d(h, w, a.dim // a.heads)
    blocks = torch.nn.ModuleList([Block(a.dim, a.heads) for _ in range(a.depth)])
    x = torch.randn(a.batch, a.tokens, a.dim)
    target = torch.randn(a.batch, a.tokens, a.dim)
    opt = torch.optim.AdamW(blocks.parameters(), lr=1e-4, betas=(0.9, 0.95), weight_decay=0.05)
    # Create the optimiser state up front, as the C++ side does in its constructor.
    for p in blocks.parameters():
        opt.state[p] = {"step": torch.tensor(0.0), "exp_avg": torch.zeros_like(p), "exp_avg_sq": torch.zeros_like(p)}
    rss_setup = rss_mb()

    def forward():
        y = x
        for blk in blocks:
            y = blk(y, rope)
        return y

    fwd = []
    for it in range(a.warmup + a.iters):
        with torch.no_grad():
            t = time.perf_counter()
            forward()
            if it >= a.warmup:
                fwd.append(time.perf_counter() - t)
    step = []
    for it in range(a.warmup + a.iters):
        t = time.perf_counter()
        opt.zero_grad(set_to_none=True)
        y = forward()
        ((y - target) * (y - target)).mean().backward()
        opt.step()
        if it >= a.warmup:
            step.append(time.perf_counter() - t)
    med = lambda v: sorted(v)[len(v) // 2]
    macs = a.depth * a.batch * a.tokens * (12.0 * a.dim ** 2 + 2.0 * a.tokens * a.dim)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({
        "impl": f"torch {torch.__version__}",
        "threads": a.threads,
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE", "unset"),
        "forward_s": med(fwd),
        "train_step_s": med(step),
        "forward_gflops": 2 * macs / med(fwd) / 1e9,
        "train_gflops": 6 * macs / med(step) / 1e9,
        "peak_rss_mb": peak,
        "rss_after_setup_mb": rss_setup,
        "peak_over_setup_mb": peak - rss_setup,
    }))


if __name__ == "__main__":
    main()
