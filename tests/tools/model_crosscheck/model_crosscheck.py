#!/usr/bin/python3
"""Independent PyTorch implementation of the DUSt3R pointmap network (float64), checked
against the C++ outputs written by model_crosscheck (gen mode), then a torch.save .pth of the
same weights (official names plus the scratch.layer_rn.N aliases) for the import check.

usage: model_crosscheck.py DIR [float32|float64] [-v]   (exit 0 ok, 1 mismatch, 77 torch missing)
The reference runs in float64 by default; float32 keeps the ViT-Large-width case within CI time.
"""
import json
import math
import struct
import sys
from collections import OrderedDict

try:
    import numpy as np
    import torch
    import torch.nn.functional as F
except ImportError as e:  # ctest SKIP_RETURN_CODE
    print("model_crosscheck.py: SKIP, %s" % e)
    sys.exit(77)

TOL = 1e-4
# Gradient tolerance when the reference itself runs in float32: a weight gradient of the DPT
# head sums ~1e5 pixel terms of both signs, so each float32 implementation is ~K*eps ~ 1e-3
# away from the exact value. precision_study.py measured it on the ViT-L-width 512x336 case
# against a float64 torch run: host3r float32 gradients are within 4.5e-4..1.9e-3 (worst
# dpt.scratch.layer1_rn), torch float32 within 4.7e-4..2.1e-3 (same tensor), forward tensors
# 1e-7..1.6e-6 for both: the float32 difference is rounding, not an error of either side.
# With the float64 reference the C++ gradients agree to ~1e-6 at the tiny sizes.
GRAD_TOL_F32 = 5e-3


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    base = 8 + n
    out = {}
    for name, e in header.items():
        if name == "__metadata__":
            continue
        assert e["dtype"] == "F32", (name, e["dtype"])
        b, t = e["data_offsets"]
        arr = np.frombuffer(data[base + b:base + t], dtype="<f4").reshape(e["shape"])
        out[name] = torch.from_numpy(arr.copy())
    return out


def rope(t, pos_y, pos_x, base):
    # t [B, H, N, D]; first half rotates with y, second with x; rotate-half within each half.
    D = t.shape[-1]
    half = D // 2
    inv = 1.0 / (base ** (torch.arange(0, half, 2, dtype=torch.float64) / half))

    def rot1d(u, p):
        ang = p.to(torch.float64)[:, None] * inv[None, :]
        ang = torch.cat([ang, ang], dim=-1)
        u1, u2 = u[..., : half // 2], u[..., half // 2:]
        rotated = torch.cat([-u2, u1], dim=-1)
        return u * ang.cos().to(u.dtype) + rotated * ang.sin().to(u.dtype)

    return torch.cat([rot1d(t[..., :half], pos_y), rot1d(t[..., half:], pos_x)], dim=-1)


class Net:
    def __init__(self, cfg, W):
        self.c = cfg
        self.W = W

    def lin(self, x, name):
        return F.linear(x, self.W[name + ".weight"], self.W[name + ".bias"])

    def ln(self, x, name):
        return F.layer_norm(x, (x.shape[-1],), self.W[name + ".weight"], self.W[name + ".bias"], eps=1e-6)

    def attn(self, q, k, v):
        s = q @ k.transpose(-1, -2) / math.sqrt(q.shape[-1])
        return s.softmax(-1) @ v

    def self_attn(self, x, name, heads, pos):
        B, N, C = x.shape
        qkv = self.lin(x, name + ".qkv").reshape(B, N, 3, heads, C // heads).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]
        q = rope(q, pos[0], pos[1], self.c["rope_base"])
        k = rope(k, pos[0], pos[1], self.c["rope_base"])
        o = self.attn(q, k, v).transpose(1, 2).reshape(B, N, C)
        return self.lin(o, name + ".proj")

    def cross_attn(self, x, y, name, heads, xpos, ypos):
        B, Nq, C = x.shape
        Nk = y.shape[1]
        q = self.lin(x, name + ".projq").reshape(B, Nq, heads, C // heads).transpose(1, 2)
        k = self.lin(y, name + ".projk").reshape(B, Nk, heads, C // heads).transpose(1, 2)
        v = self.lin(y, name + ".projv").reshape(B, Nk, heads, C // heads).transpose(1, 2)
        q = rope(q, xpos[0], xpos[1], self.c["rope_base"])
        k = rope(k, ypos[0], ypos[1], self.c["rope_base"])
        o = self.attn(q, k, v).transpose(1, 2).reshape(B, Nq, C)
        return self.lin(o, name + ".proj")

    def mlp(self, x, name):
        return self.lin(F.gelu(self.lin(x, name + ".fc1")), name + ".fc2")

    def encode(self, img):
        p = self.c["patch_size"]
        x = F.conv2d(img, self.W["patch_embed.proj.weight"], self.W["patch_embed.proj.bias"], stride=p)
        B, C, h, w = x.shape
        x = x.flatten(2).transpose(1, 2)
        ys, xs = torch.meshgrid(torch.arange(h), torch.arange(w), indexing="ij")
        pos = (ys.reshape(-1), xs.reshape(-1))
        for i in range(self.c["enc_depth"]):
            b = "enc_blocks.%d" % i
            x = x + self.self_attn(self.ln(x, b + ".norm1"), b + ".attn", self.c["enc_heads"], pos)
            x = x + self.mlp(self.ln(x, b + ".norm2"), b + ".mlp")
        return self.ln(x, "enc_norm"), pos, (h, w)

    def dec_block(self, x, y, b, xpos, ypos):
        heads = self.c["dec_heads"]
        x = x + self.self_attn(self.ln(x, b + ".norm1"), b + ".attn", heads, xpos)
        yn = self.ln(y, b + ".norm_y")
        x = x + self.cross_attn(self.ln(x, b + ".norm2"), yn, b + ".cross_attn", heads, xpos, ypos)
        return x + self.mlp(self.ln(x, b + ".norm3"), b + ".mlp")

    def conv(self, x, name, stride=1, pad=0, bias=True):
        return F.conv2d(x, self.W[name + ".weight"], self.W[name + ".bias"] if bias else None, stride=stride, padding=pad)

    def dpt(self, h, maps, hw):
        gh, gw = hw
        d = self.c["dec_depth"]
        hooks = [0, d * 2 // 4, d * 3 // 4, d]
        t = [maps[i].transpose(1, 2).reshape(maps[i].shape[0], -1, gh, gw) for i in hooks]
        ap = h + ".dpt.act_postprocess."
        W = self.W
        L = [
            F.conv_transpose2d(self.conv(t[0], ap + "0.0"), W[ap + "0.1.weight"], W[ap + "0.1.bias"], stride=4),
            F.conv_transpose2d(self.conv(t[1], ap + "1.0"), W[ap + "1.1.weight"], W[ap + "1.1.bias"], stride=2),
            self.conv(t[2], ap + "2.0"),
            self.conv(self.conv(t[3], ap + "3.0"), ap + "3.1", stride=2, pad=1),
        ]
        s = h + ".dpt.scratch."
        L = [self.conv(l, s + "layer%d_rn" % (i + 1), pad=1, bias=False) for i, l in enumerate(L)]

        def rcu(x, n):
            return self.conv(F.relu(self.conv(F.relu(x), n + ".conv1", pad=1)), n + ".conv2", pad=1) + x

        def fuse(n, x0, x1=None):
            r = s + "refinenet%d" % n
            out = x0
            if x1 is not None:
                out = out + rcu(x1, r + ".resConfUnit1")
            out = rcu(out, r + ".resConfUnit2")
            out = F.interpolate(out, scale_factor=2, mode="bilinear", align_corners=True)
            return self.conv(out, r + ".out_conv")

        p4 = fuse(4, L[3])[:, :, : L[2].shape[2], : L[2].shape[3]]
        p3 = fuse(3, p4, L[2])
        p2 = fuse(2, p3, L[1])
        p1 = fuse(1, p2, L[0])
        out = self.conv(p1, h + ".dpt.head.0", pad=1)
        out = F.interpolate(out, scale_factor=2, mode="bilinear", align_corners=True)
        out = F.relu(self.conv(out, h + ".dpt.head.2", pad=1))
        return self.conv(out, h + ".dpt.head.4")

    def linear_head(self, h, maps, hw):
        gh, gw = hw
        p = self.c["patch_size"]
        f = self.lin(maps[-1], h + ".proj")
        f = f.transpose(1, 2).reshape(f.shape[0], -1, gh, gw)
        return F.pixel_shuffle(f, p)

    @staticmethod
    def post(raw):
        f = raw.permute(0, 2, 3, 1)
        xyz = f[..., :3]
        d = xyz.norm(dim=-1, keepdim=True)
        pts = xyz / d.clip(min=1e-8) * torch.expm1(d)
        return pts, 1 + f[..., 3].exp()

    def forward(self, img1, img2):
        e1, pos1, hw1 = self.encode(img1)
        e2, pos2, hw2 = self.encode(img2)
        m1, m2 = [e1], [e2]
        x1, x2 = self.lin(e1, "decoder_embed"), self.lin(e2, "decoder_embed")
        for i in range(self.c["dec_depth"]):
            n1 = self.dec_block(x1, x2, "dec_blocks.%d" % i, pos1, pos2)
            n2 = self.dec_block(x2, x1, "dec_blocks2.%d" % i, pos2, pos1)
            x1, x2 = n1, n2
            m1.append(x1)
            m2.append(x2)
        m1[-1] = self.ln(m1[-1], "dec_norm")
        m2[-1] = self.ln(m2[-1], "dec_norm")
        head = self.dpt if self.c["head"] == "dpt" else self.linear_head
        h1 = head("downstream_head1", m1, hw1)
        h2 = head("downstream_head2", m2, hw2)
        return m1, m2, h1, h2, self.post(h1), self.post(h2)


def rel(a, b):
    a = a.to(torch.float64)
    b = b.to(torch.float64)
    return ((a - b).abs().max() / b.abs().max().clamp(min=1e-30)).item()


def main():
    d = sys.argv[1]
    dt = torch.float32 if "float32" in sys.argv[2:] else torch.float64
    cfg = json.load(open(d + "/config.json"))
    weights = read_safetensors(d + "/weights.safetensors")
    cpp = read_safetensors(d + "/cpp.safetensors")
    W = {k: v.to(dt).requires_grad_(k in cfg["grads"]) for k, v in weights.items()}
    net = Net(cfg, W)
    m1, m2, h1, h2, (p1, c1), (p2, c2) = net.forward(cpp["img1"].to(dt), cpp["img2"].to(dt))
    loss = (p1 * cpp["g1"].to(dt)).sum() + (c1 * cpp["g2"].to(dt)).sum() + \
        (p2 * cpp["g3"].to(dt)).sum() + (c2 * cpp["g4"].to(dt)).sum()
    loss.backward()
    checks = [("enc1", m1[0]), ("enc2", m2[0])]
    for i in range(cfg["dec_depth"]):
        checks += [("dec1.%d" % i, m1[i + 1]), ("dec2.%d" % i, m2[i + 1])]
    checks += [("head1", h1), ("head2", h2), ("pts1", p1), ("conf1", c1), ("pts2", p2), ("conf2", c2),
               ("loss", loss.reshape(()))]
    checks += [("grad." + n, W[n].grad) for n in cfg["grads"]]
    bad = 0
    worst = 0.0
    for name, ref in checks:
        got = cpp[name]
        if tuple(got.shape) != tuple(ref.shape):
            print("  %-60s shape %s, torch %s" % (name, tuple(got.shape), tuple(ref.shape)))
            bad += 1
            continue
        r = rel(got, ref.detach())
        worst = max(worst, r)
        tol = GRAD_TOL_F32 if (dt == torch.float32 and name.startswith("grad.")) else TOL
        ok = r <= tol
        bad += not ok
        if not ok or "-v" in sys.argv:
            print("  %-60s rel %.2e %s" % (name, r, "ok" if ok else "FAIL"))
    print("model_crosscheck.py: %s: %d tensors compared, worst max|diff|/max|ref| %.2e, %s"
          % (d, len(checks), worst, "FAILED" if bad else "ok"))

    # .pth with the official layout: {'model': state_dict, 'args': ...}; the DPT convs appear
    # under both names sharing one tensor, as in DUSt3R's checkpoints.
    sd = OrderedDict()
    for k, v in weights.items():
        sd[k] = v
        for h in ("downstream_head1", "downstream_head2"):
            for i in range(4):
                if k == "%s.dpt.scratch.layer%d_rn.weight" % (h, i + 1):
                    sd["%s.dpt.scratch.layer_rn.%d.weight" % (h, i)] = v
    torch.save({"model": sd, "args": "AsymmetricCroCo3DStereo(test)"}, d + "/model.pth")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
