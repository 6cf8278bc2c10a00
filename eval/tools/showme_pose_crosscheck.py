#!/usr/bin/python3
"""Cross-check of `host3r eval poses` against an independent numpy implementation of the
SHOWMe pose protocol (eval/README.md), written the way the public script
evaluation/eval_colmap_rel_pose_latest.py computes it (all-pairs RRE by arccos, Procrustes
with scale, all-pairs RTE on the aligned estimate, counts over N^2).

Usage: showme_pose_crosscheck.py HOST3R_BINARY WORK_DIR
Builds a SHOWMe-layout fixture (icp_res/%010d/f_trans.txt) and an estimate JSON with noise, a
similarity offset and missing frames, runs host3r, and compares every aggregate number.
Exit status 0 when all agree to 1e-6 (relative)."""
import json, os, subprocess, sys
import numpy as np


def rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def procrustes(s1, s2):
    """Similarity s2 ~ scale R s1 + t (3xN inputs), the textbook Umeyama/Procrustes."""
    mu1, mu2 = s1.mean(1, keepdims=True), s2.mean(1, keepdims=True)
    x1, x2 = s1 - mu1, s2 - mu2
    var1 = np.sum(x1 ** 2)
    u, _, vh = np.linalg.svd(x1 @ x2.T)
    z = np.eye(3)
    z[-1, -1] = np.sign(np.linalg.det(u @ vh))
    r = vh.T @ z @ u.T
    scale = np.trace(r @ (x1 @ x2.T)) / var1
    t = mu2 - scale * (r @ mu1)
    return scale * (r @ s1) + t


def reference(gt, est, n_total):
    ids = sorted(est)
    rg = np.array([gt[i][:3, :3] for i in ids])
    re = np.array([est[i][:3, :3] for i in ids])
    cg = np.array([gt[i][:3, 3] for i in ids])
    ce = np.array([est[i][:3, 3] for i in ids])
    rel_g = np.transpose(rg, (0, 2, 1))[:, None] @ rg[None]  # [i, j] = R_i^T R_j
    rel_e = np.transpose(re, (0, 2, 1))[:, None] @ re[None]
    tr = np.trace(np.transpose(rel_g, (0, 1, 3, 2)) @ rel_e, axis1=2, axis2=3)
    rre = np.degrees(np.arccos(np.clip((tr - 1) / 2, -1, 1)))
    ce_al = procrustes(ce.T, cg.T).T
    rte = np.linalg.norm((cg[:, None] - cg[None]) - (ce_al[:, None] - ce_al[None]), axis=2)
    out = {"rre": rre.mean(), "rte": rte.mean(), "ate": np.linalg.norm(cg - ce_al, axis=1).mean(),
           "det": 100.0 * len(ids) / n_total}
    for deg, m in [(5, .05), (10, .10), (15, .15), (20, .20), (25, .25), (30, .30)]:
        out[f"{deg}"] = 100.0 * np.logical_and(rre < deg, rte < m).sum() / n_total ** 2
    return out


def main():
    host3r, work = sys.argv[1], sys.argv[2]
    rng = np.random.default_rng(0)
    n = 40
    seq = os.path.join(work, "showme", "20220101000000")
    gt = {}
    for i in range(n):
        a = 2 * np.pi * i / n
        t = np.eye(4)
        t[:3, :3] = rot([0.2, 1, 0.1], a) @ rot([1, 0, 0], 0.3 * np.sin(2 * a))
        t[:3, 3] = [0.45 * np.cos(a), 0.1 * np.sin(3 * a), 0.45 * np.sin(a)]
        gt[i] = t  # world_from_cam = f_trans
        d = os.path.join(seq, "icp_res", f"{i:010d}")
        os.makedirs(d, exist_ok=True)
        np.savetxt(os.path.join(d, "f_trans.txt"), t)
    q, s, u = rot([1, 2, 3], 0.8), 2.5, np.array([0.3, -1.0, 2.0])
    est = {}
    for i in range(n):
        if i in (3, 17, 18, 30):
            continue
        noisy = gt[i].copy()
        noisy[:3, :3] = noisy[:3, :3] @ rot(rng.normal(size=3), np.radians(rng.uniform(0, 25)))
        noisy[:3, 3] += rng.normal(scale=0.04, size=3)
        e = np.eye(4)
        e[:3, :3] = q @ noisy[:3, :3]
        e[:3, 3] = s * (q @ noisy[:3, 3]) + u
        est[i] = e
    est_path = os.path.join(work, "est.json")
    with open(est_path, "w") as f:
        json.dump({"frames": [{"id": f"{i:010d}", "world_from_cam": est[i].tolist()} for i in est]}, f)
    out_dir = os.path.join(work, "out")
    subprocess.run([host3r, "eval", "--log-level", "warn", "poses", "--gt", seq, "--est", est_path, "--out", out_dir],
                   check=True, stdout=subprocess.DEVNULL)
    res = json.load(open(os.path.join(out_dir, "results.json")))
    agg = res["pose"]["aggregate"]
    got = {"rre": agg["rre_mean_deg"], "rte": agg["rte_mean_m"], "ate": agg["abs_trans_err_mean_m"],
           "det": agg["detection_rate_percent"]}
    for t in agg["thresholds"]:
        got[f"{t['deg']:g}"] = t["score_percent"]
    ref = reference(gt, est, n)
    bad = [k for k in ref if abs(ref[k] - got[k]) > 1e-6 * max(1.0, abs(ref[k]))]
    for k in ref:
        print(f"{k:>4}: numpy {ref[k]:.9f}  host3r {got[k]:.9f}")
    if res["deviations"]:
        print("unexpected deviations:", res["deviations"])
        return 1
    if bad:
        print("MISMATCH:", bad)
        return 1
    print("all agree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
