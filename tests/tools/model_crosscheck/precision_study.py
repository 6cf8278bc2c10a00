#!/usr/bin/python3
"""Where does a gradient mismatch come from: the C++ engine or float32 rounding?

Runs the independent PyTorch reference of model_crosscheck.py twice on a case directory that
`model_crosscheck gen` wrote (weights, inputs, C++ outputs): once in float64 (the exact value up
to ~1e-15) and once in float32 (what PyTorch computes in practice). For every checked tensor it
prints max|diff|/max|ref| of the C++ float32 result and of PyTorch float32, both against the
float64 run. If the C++ error is of the size of PyTorch's own float32 error, the difference
between the two float32 implementations is rounding, not a bug.

usage: precision_study.py DIR     (DIR from a model_crosscheck gen run, e.g. the ctest case
                                   build/default/tests/tools/model_crosscheck/vitl_reduced)
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import json  # noqa: E402

import torch  # noqa: E402

import model_crosscheck as mc  # noqa: E402


def run(d, cfg, weights, cpp, dt):
    W = {k: v.to(dt).requires_grad_(k in cfg["grads"]) for k, v in weights.items()}
    net = mc.Net(cfg, W)
    m1, m2, h1, h2, (p1, c1), (p2, c2) = net.forward(cpp["img1"].to(dt), cpp["img2"].to(dt))
    loss = (p1 * cpp["g1"].to(dt)).sum() + (c1 * cpp["g2"].to(dt)).sum() + \
        (p2 * cpp["g3"].to(dt)).sum() + (c2 * cpp["g4"].to(dt)).sum()
    loss.backward()
    out = {"enc1": m1[0], "enc2": m2[0], "head1": h1, "head2": h2, "pts1": p1, "conf1": c1, "pts2": p2,
           "conf2": c2}
    for i in range(cfg["dec_depth"]):
        out["dec1.%d" % i] = m1[i + 1]
        out["dec2.%d" % i] = m2[i + 1]
    for n in cfg["grads"]:
        out["grad." + n] = W[n].grad
    return {k: v.detach().to(torch.float64) for k, v in out.items()}


def main():
    d = sys.argv[1]
    torch.set_num_threads(int(os.environ.get("OMP_NUM_THREADS", "2")))
    cfg = json.load(open(d + "/config.json"))
    weights = mc.read_safetensors(d + "/weights.safetensors")
    cpp = mc.read_safetensors(d + "/cpp.safetensors")
    ref = run(d, cfg, weights, cpp, torch.float64)
    f32 = run(d, cfg, weights, cpp, torch.float32)
    print("%-62s %12s %12s %8s" % ("tensor", "host3r f32", "torch f32", "ratio"))
    worst_cpp = worst_t32 = 0.0
    for name, r in ref.items():
        a = mc.rel(cpp[name], r)
        b = mc.rel(f32[name], r)
        worst_cpp = max(worst_cpp, a)
        worst_t32 = max(worst_t32, b)
        print("%-62s %12.2e %12.2e %8.2f" % (name, a, b, a / max(b, 1e-30)))
    print("worst: host3r %.2e, torch float32 %.2e (max|diff|/max|ref| against torch float64)" % (worst_cpp, worst_t32))


if __name__ == "__main__":
    main()
