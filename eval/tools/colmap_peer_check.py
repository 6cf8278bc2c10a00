#!/usr/bin/python3
"""End-to-end check of the COLMAP peer (`host3r eval colmap`) against known poses.

usage: colmap_peer_check.py HOST3R_EXE WORK_DIR [DATAGEN_CONFIG]

1. Writes a 'speckled' box (a subdivided cube with random per-vertex colours, so that SIFT
   finds features; the datagen hand-object renders are too plain for COLMAP) as a PLY.
2. Renders 20 orbit views at 640x480 with `host3r render` (EGL) and turns them into a frames/
   masks folder (%010d.png) and a GT poses.json (world_from_cam = inverse of cameras.json's
   cam_from_world).
3. Runs `host3r eval colmap --frames --masks`, then `host3r eval poses` on its poses.json.
4. Fails unless COLMAP registered at least 80 % of the frames, the mean RRE is under 2 deg,
   the estimated focal is within 5 % of the true one, and the peer's files are complete.
5. `--expert --budget 300` on the same frames: the attempt log lists every expert setting
   (run or skipped, with the reason), the kept attempt registers every frame and its poses
   score >= 95 % at 5 cm & 5 deg; on featureless frames every attempt runs, none registers, and
   the result is "0/N frames registered" with every frame failed, not an error.
6. With DATAGEN_CONFIG (CTest passes configs/demo/sequence_showme.yaml, bench/e2e's SHOWMe-like
   appearance: printed-packaging textures, skin texture): `host3r datagen sequence` (24 frames,
   640x360), the plain peer on its rgb/ and mask/, `host3r eval run --sequence SEQ --est PEER`;
   checks that the report's detection rate is COLMAP's registered fraction, and that COLMAP
   registers at least a quarter of the frames (12 of 24 when written) with a mean RRE under
   5 deg on them: the product textures give SIFT what a real video gives it.
"""
import json
import os
import random
import shutil
import struct
import subprocess
import sys
import zlib


def write_gray_png(path, w, h, level):
    """A uniform grey 8-bit PNG (no features for SIFT)."""
    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xffffffff)
    raw = b"".join(b"\x00" + bytes([level]) * w for _ in range(h))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def speckled_box(path, n=24, half=0.1, seed=3):
    rng = random.Random(seed)
    verts, faces, index = [], [], {}

    def vid(p):
        key = tuple(round(c, 9) for c in p)
        if key not in index:
            index[key] = len(verts)
            g = rng.random()
            verts.append((p, (int(255 * g), int(255 * (1 - g) * rng.random()), int(255 * rng.random()))))
        return index[key]

    for axis in range(3):
        for sign in (-1, 1):
            u, v = [a for a in range(3) if a != axis]
            for i in range(n):
                for j in range(n):
                    quad = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        p = [0.0, 0.0, 0.0]
                        p[axis] = sign * half
                        p[u] = -half + 2 * half * (i + di) / n
                        p[v] = -half + 2 * half * (j + dj) / n
                        quad.append(vid(p))
                    a, b, c, d = quad
                    if sign > 0:
                        faces += [(a, b, c), (a, c, d)]
                    else:
                        faces += [(a, c, b), (a, d, c)]
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
                "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face %d\n"
                "property list uchar int vertex_indices\nend_header\n" % (len(verts), len(faces)))
        for p, c in verts:
            f.write("%.6f %.6f %.6f %d %d %d\n" % (p[0], p[1], p[2], c[0], c[1], c[2]))
        for a, b, c in faces:
            f.write("3 %d %d %d\n" % (a, b, c))


def invert(m):
    r = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(r[i][k] * m[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]


def main():
    host3r, work = sys.argv[1], sys.argv[2]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    mesh = os.path.join(work, "box.ply")
    speckled_box(mesh)
    render = os.path.join(work, "render")
    views = 20
    subprocess.run([host3r, "render", "--mesh", mesh, "--out", render, "--size", "640x480", "--views", str(views),
                    "--elevation", "25", "--background", "0.1,0.1,0.1"], check=True, stdout=subprocess.DEVNULL)
    cams = json.load(open(os.path.join(render, "cameras.json")))
    frames, masks = os.path.join(work, "frames"), os.path.join(work, "masks")
    os.makedirs(frames)
    os.makedirs(masks)
    names = sorted(os.listdir(render))
    gt = []
    for k, cam in enumerate(cams):
        rgb = [n for n in names if n.endswith("_rgb.png")][k]
        mask = rgb.replace("_rgb.png", "_mask.png")
        shutil.copy(os.path.join(render, rgb), os.path.join(frames, "%010d.png" % k))
        shutil.copy(os.path.join(render, mask), os.path.join(masks, "%010d.png" % k))
        m = cam["cam_from_world"]
        m = [m[4 * r:4 * r + 4] for r in range(4)] if len(m) == 16 else m
        gt.append({"id": k, "world_from_cam": invert(m)})
    gt_path = os.path.join(work, "gt_poses.json")
    json.dump({"format": "host3r.poses", "frames": gt}, open(gt_path, "w"))

    peer = os.path.join(work, "peer")
    subprocess.run([host3r, "eval", "--log-level", "warn", "colmap", "--frames", frames, "--masks", masks, "--out", peer],
                   check=True)
    for f in ("poses.json", "intrinsics.json", "points.ply", "colmap_peer.json", "colmap/images.txt"):
        if not os.path.exists(os.path.join(peer, f)):
            print("FAIL: the peer wrote no %s" % f)
            return 1
    def score(peer_dir, method, out):
        """`host3r eval poses` of a peer folder against the GT: the aggregate of results.json."""
        subprocess.run([host3r, "eval", "--log-level", "warn", "poses", "--gt", gt_path, "--est",
                        os.path.join(peer_dir, "poses.json"), "--method", method, "--out", out], check=True,
                       stdout=subprocess.DEVNULL)
        return json.load(open(os.path.join(out, "results.json")))["pose"]["aggregate"]

    res = score(peer, "COLMAP", os.path.join(work, "eval"))
    intr = json.load(open(os.path.join(peer, "intrinsics.json")))
    focal_err = abs(intr["fx"] - cams[0]["fx"]) / cams[0]["fx"]
    summary = "detection %.1f %%, RRE %.3f deg, RTE %.4f m, focal %.1f px (true %.1f)" % (
        res["detection_rate_percent"], res["rre_mean_deg"] or float("nan"), res["rte_mean_m"] or float("nan"),
        intr["fx"], cams[0]["fx"])
    ok = res["detection_rate_percent"] >= 80 and res["rre_mean_deg"] < 2.0 and focal_err < 0.05
    print(("colmap peer: " if ok else "FAIL: ") + summary)
    if not ok:
        return 1
    # The expert: every setting logged, the kept one registers every frame.
    expert = os.path.join(work, "peer_expert")
    subprocess.run([host3r, "eval", "--log-level", "warn", "colmap", "--frames", frames, "--masks", masks, "--out",
                    expert, "--expert", "--budget", "300"], check=True)
    info = json.load(open(os.path.join(expert, "colmap_peer.json")))
    labels = [a["attempt"] for a in info["attempts"]]
    if len(labels) != 9 or len(set(labels)) != 9:
        print("FAIL: the expert's attempt log lists %s, expected 9 distinct settings" % labels)
        return 1
    for a in info["attempts"]:
        if "skipped" not in a and not all(k in a for k in ("num_registered", "mean_reprojection_error_px", "steps")):
            print("FAIL: attempt %s has neither counts nor a skip reason" % a["attempt"])
            return 1
    if info["chosen"] is None or info["num_registered"] != views:
        print("FAIL: the expert kept %s with %d/%d frames" % (info["chosen"], info["num_registered"], views))
        return 1
    agg = score(expert, "COLMAP expert", os.path.join(work, "eval_expert"))
    at5 = [t for t in agg["thresholds"] if abs(t["deg"] - 5) < 1e-9]
    score5 = at5[0]["score_percent"] if at5 else float("nan")
    print("colmap expert: kept '%s', %d/%d frames, @5cm&5deg %.1f %%, %d attempts logged" % (
        info["chosen"], info["num_registered"], views, score5, len(labels)))
    if not score5 >= 95:
        print("FAIL: the expert's poses score %.1f %% at 5 cm & 5 deg" % score5)
        return 1
    # Featureless frames: a result with nothing registered, not a crash or an error.
    blank = os.path.join(work, "blank")
    os.makedirs(blank)
    for k in range(6):
        write_gray_png(os.path.join(blank, "%010d.png" % k), 160, 120, 128)
    peer_b = os.path.join(work, "peer_blank")
    r = subprocess.run([host3r, "eval", "--log-level", "warn", "colmap", "--frames", blank, "--out", peer_b,
                        "--expert", "--budget", "120"], capture_output=True, text=True)
    blank_info = json.load(open(os.path.join(peer_b, "colmap_peer.json")))
    blank_poses = json.load(open(os.path.join(peer_b, "poses.json")))
    run_attempts = [a for a in blank_info["attempts"] if "skipped" not in a]
    if (r.returncode != 0 or "registered 0/6 frames" not in r.stdout or blank_info["num_registered"] != 0 or
            sorted(blank_poses["failed"]) != list(range(6)) or not run_attempts or
            any(a["num_registered"] != 0 for a in run_attempts)):
        print("FAIL: featureless frames: exit %d, stdout %r, stderr %r" % (r.returncode, r.stdout, r.stderr))
        return 1
    print("featureless frames: 0/6 registered, %d attempts run" % len(run_attempts))
    if len(sys.argv) > 3:
        seq, peer2, out2 = (os.path.join(work, d) for d in ("seq", "peer_seq", "eval_seq"))
        subprocess.run([host3r, "datagen", "sequence", "--config", sys.argv[3], "--out", seq, "--set",
                        "sequence.frames=24", "--set", "sequence.resolution=[640,360]"], check=True,
                       stdout=subprocess.DEVNULL)
        subprocess.run([host3r, "eval", "--log-level", "warn", "colmap", "--frames", os.path.join(seq, "rgb"),
                        "--masks", os.path.join(seq, "mask"), "--out", peer2], check=True)
        subprocess.run([host3r, "eval", "--log-level", "warn", "run", "--sequence", seq, "--est", peer2, "--method",
                        "COLMAP", "--out", out2], check=True, stdout=subprocess.DEVNULL)
        peer_info = json.load(open(os.path.join(peer2, "colmap_peer.json")))
        det = json.load(open(os.path.join(out2, "results.json")))["pose"]["aggregate"]["detection_rate_percent"]
        expected = 100.0 * peer_info["num_registered"] / peer_info["num_frames"]
        print("datagen sequence: COLMAP registered %d/%d frames; report detection %.1f %%" % (
            peer_info["num_registered"], peer_info["num_frames"], det))
        if abs(det - expected) > 1e-9 or peer_info["num_frames"] != 24:
            print("FAIL: detection %.3f, expected %.3f" % (det, expected))
            return 1
        rre = json.load(open(os.path.join(out2, "results.json")))["pose"]["aggregate"]["rre_mean_deg"]
        print("datagen sequence: mean RRE %.2f deg on the registered frames" % rre)
        if peer_info["num_registered"] < 6 or not rre < 5.0:
            print("FAIL: on the product-textured sequence COLMAP registered %d/24 frames (>= 6 expected), "
                  "mean RRE %.2f deg (< 5 expected)" % (peer_info["num_registered"], rre))
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
