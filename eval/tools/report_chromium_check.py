#!/usr/bin/python3
"""Renders host3r's HTML evaluation report in headless Chromium and fails on any error.

usage: report_chromium_check.py HOST3R_EXE WORK_DIR [CHROMIUM]

1. Builds a synthetic-sequence fixture (the `host3r datagen sequence` layout: sequence.json,
   intrinsics.json, poses.json, gt_mesh/ho/homesh.obj) and an estimate in the `host3r infer`
   layout (a similarity of GT plus noise, two frames missing) with a mesh in the `host3r recon`
   layout, then runs `host3r eval run --sequence ... --est ... --mesh ...`.
2. Copies report.html and appends a checker script; loads it with
   `chromium --headless --dump-dom` and reads the checker's verdict from the dumped DOM:
   no script error, as many <svg> elements in the DOM as "<svg" in the file and none nested in
   another (no unclosed element), every SVG laid out with a non-empty box and drawn content,
   the sections present.
3. Fails on console errors in Chromium's log and on a blank screenshot.
Exit 0 on success; prints what failed otherwise.
"""
import json
import math
import os
import re
import shutil
import subprocess
import sys


def rot(axis, angle):
    x, y, z = axis
    n = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / n, y / n, z / n
    c, s, t = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def apply(r, v):
    return [sum(r[i][k] * v[k] for k in range(3)) for i in range(3)]


def pose(r, t):
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0, 0, 0, 1]]


def icosphere_obj(radius, centre):
    p = (1 + 5 ** 0.5) / 2
    v = [(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p), (0, -1, -p), (0, 1, -p),
         (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    verts = []
    for a in v:
        n = math.sqrt(sum(c * c for c in a))
        verts.append([centre[i] + radius * a[i] / n for i in range(3)])
    return verts, f


def write_obj(path, verts, faces):
    with open(path, "w") as out:
        for v in verts:
            out.write("v %.9f %.9f %.9f\n" % tuple(v))
        for f in faces:
            out.write("f %d %d %d\n" % (f[0] + 1, f[1] + 1, f[2] + 1))


def make_fixture(work):
    seq = os.path.join(work, "seq_0001")
    infer = os.path.join(work, "infer")
    recon = os.path.join(work, "recon")
    for d in (os.path.join(seq, "gt_mesh", "ho"), infer, recon):
        os.makedirs(d, exist_ok=True)
    gt, est = [], []
    s, r_es = 0.4, rot((0.3, 1.0, -0.2), 0.9)
    t_es = [0.1, -0.2, 0.5]
    for i in range(24):
        a = 2 * math.pi * i / 24
        r = rot((0.1, 1.0, 0.0), a)
        c = apply(r, [0.0, 0.0, -0.45])
        gt.append({"id": i, "world_from_cam": pose(r, c)})
        if i in (7, 15):
            continue
        noise = rot((1.0, 0.2 * i, 0.5), math.radians(2.0 + (i % 5)))
        re = matmul(r_es, matmul(r, noise))
        ce = [s * x + t for x, t in zip(apply(r_es, [c[0] + 0.01 * math.sin(i), c[1], c[2]]), t_es)]
        est.append({"id": i, "world_from_cam": pose(re, ce)})
    json.dump({"format": "host3r.poses", "frames": gt}, open(os.path.join(seq, "poses.json"), "w"))
    json.dump({"format": "host3r.poses", "frames": est, "failed": [7, 15]}, open(os.path.join(infer, "poses.json"), "w"))
    json.dump({"width": 96, "height": 72, "fx": 110.0, "fy": 110.0, "cx": 48.0, "cy": 36.0,
               "K": [[110.0, 0, 48.0], [0, 110.0, 36.0], [0, 0, 1]]}, open(os.path.join(seq, "intrinsics.json"), "w"))
    json.dump({"format": "host3r.mv_obman.sequence", "seed": 1}, open(os.path.join(seq, "sequence.json"), "w"))
    verts, faces = icosphere_obj(0.05, [0.0, 0.0, 0.0])
    write_obj(os.path.join(seq, "gt_mesh", "ho", "homesh.obj"), verts, faces)
    pred = [[s * x + t for x, t in zip(apply(r_es, [v[0] * 1.05, v[1], v[2]]), t_es)] for v in verts]
    write_obj(os.path.join(recon, "mesh.obj"), pred, faces)
    return seq, infer, recon


CHECKER = r"""
<script>
(function () {
  var errors = [];
  window.addEventListener('error', function (e) { errors.push('script error: ' + e.message); });
  window.addEventListener('load', function () {
    var svgs = document.querySelectorAll('svg');
    if (svgs.length !== EXPECTED_SVGS) errors.push('DOM has ' + svgs.length + ' svg elements, file has EXPECTED_SVGS');
    svgs.forEach(function (svg, i) {
      if (svg.parentElement && svg.parentElement.closest('svg')) errors.push('svg ' + i + ' (' + svg.id + ') is nested in another svg (an unclosed element)');
      var box = svg.getBoundingClientRect();
      if (!(box.width > 10 && box.height > 10)) errors.push('svg ' + i + ' (' + svg.id + ') laid out at ' + box.width + 'x' + box.height);
      var drawn = svg.querySelectorAll('path, polyline, line, circle, rect, polygon').length;
      if (drawn === 0) errors.push('svg ' + i + ' (' + svg.id + ') draws nothing');
      try {
        var bb = svg.getBBox();
        if (!(bb.width > 0 && bb.height > 0)) errors.push('svg ' + i + ' (' + svg.id + ') has an empty bounding box');
      } catch (err) { errors.push('svg ' + i + ' getBBox: ' + err); }
    });
    if (document.querySelectorAll('parsererror').length) errors.push('parser error element in the DOM');
    // Tables never widen the page: each sits in a scrolling box within the window.
    var page = document.documentElement;
    if (page.scrollWidth > page.clientWidth + 1) errors.push('page is ' + page.scrollWidth + ' px wide in a ' + page.clientWidth + ' px window');
    document.querySelectorAll('table').forEach(function (t, i) {
      if (!t.parentElement || !t.parentElement.classList.contains('table-wrap')) errors.push('table ' + i + ' is not in a scrolling box');
    });
    REQUIRED.forEach(function (t) {
      if (document.body.textContent.indexOf(t) < 0) errors.push('missing text: ' + t);
    });
    var out = document.createElement('pre');
    out.id = 'host3r-check';
    out.textContent = errors.length ? 'FAIL\n' + errors.join('\n') : 'OK ' + svgs.length + ' svg';
    document.body.appendChild(out);
  });
})();
</script>
"""

REQUIRED = ["Deviations from the protocol", "Rigid transformation (pose) evaluation",
            "Reconstruction evaluation", "seq_0001"]


def main():
    host3r, work = sys.argv[1], sys.argv[2]
    chromium = sys.argv[3] if len(sys.argv) > 3 else shutil.which("chromium") or "/usr/bin/chromium"
    if not os.path.exists(chromium):
        print("FAIL: chromium not found (%s); scripts/deps lists it: run scripts/setup" % chromium)
        return 1
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    seq, infer, recon = make_fixture(work)
    out = os.path.join(work, "eval")
    subprocess.run([host3r, "eval", "--log-level", "warn", "run", "--sequence", seq, "--est", infer, "--mesh", recon, "--out", out,
                    "--samples", "20000"], check=True, stdout=subprocess.DEVNULL)
    html = open(os.path.join(out, "report.html"), encoding="utf-8").read()
    n_svg = len(re.findall(r"<svg[\s>]", html))
    if n_svg < 6:
        print("FAIL: the report has only %d SVG plots" % n_svg)
        return 1
    checker = CHECKER.replace("EXPECTED_SVGS", str(n_svg)).replace("REQUIRED", json.dumps(REQUIRED))
    if "</body>" not in html:
        print("FAIL: report.html has no </body>")
        return 1
    checked = os.path.join(work, "report_checked.html")
    open(checked, "w", encoding="utf-8").write(html.replace("</body>", checker + "</body>"))
    profile = os.path.join(work, "chromium-profile")
    base = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-extensions",
            "--user-data-dir=" + profile, "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000"]
    dom = subprocess.run(base + ["--window-size=900,2400", "--dump-dom", "file://" + checked], capture_output=True, text=True, timeout=120)
    m = re.search(r'<pre id="host3r-check">(.*?)</pre>', dom.stdout, re.S)
    if dom.returncode != 0 or not m:
        print("FAIL: chromium exit %d, no checker verdict in the DOM\n%s" % (dom.returncode, dom.stderr[-3000:]))
        return 1
    verdict = m.group(1)
    console = [l for l in dom.stderr.splitlines() if "CONSOLE" in l or "Uncaught" in l]
    if not verdict.startswith("OK") or console:
        print("FAIL: %s\n%s" % (verdict, "\n".join(console)))
        return 1
    shot = os.path.join(work, "report.png")
    subprocess.run(base + ["--window-size=1200,2400", "--screenshot=" + shot, "file://" + os.path.join(out, "report.html")],
                   capture_output=True, timeout=120)
    if not os.path.exists(shot) or os.path.getsize(shot) < 20000:
        print("FAIL: screenshot missing or nearly blank (%s bytes)" % (os.path.getsize(shot) if os.path.exists(shot) else 0))
        return 1
    print("report renders in %s: %s; screenshot %s (%d bytes)" % (chromium, verdict, shot, os.path.getsize(shot)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
