#!/usr/bin/env python3
"""Paired comparison of two models on the same held-out validation pairs.

Each input is the per-pair JSON lines of `host3r train --eval-only ... --pairs-out FILE` (one
record per pair: scene, view1, view2, rotation_deg = the infer-route rotation error of the pair,
true_rotation_deg, rotation_angle_deg, gt_matches_rotation_deg). Both files must hold the same
pairs (the same --val shards, run.val_pairs and run.val_seed); the differences (variant minus
baseline) come with 95 % bootstrap intervals over pairs, resampled together for both models:
  all pairs: median rotation error, share under 15 deg;
  pairs <= 60 deg apart: median rotation error, share under 15 deg;
  all pairs: rotation scale (median of estimated / true rotation angle; 1 = no shrinkage).
A variant is better in a column when the interval excludes 0 on the good side.

  bench/recipes/paired_pairs.py BASELINE.jsonl VARIANT.jsonl [--name NAME] [--resamples N] [--seed S]
      [--json] [--json-out FILE]

Prints one Markdown row (or, with --json, one JSON object; --json-out writes the object to FILE
as well as printing the row). Standard library only.
"""
import argparse
import json
import random
import sys


def load(path):
    pairs = {}
    with open(path) as fh:
        for n, line in enumerate(fh, 1):
            line = line.strip()
            if not line:
                continue
            try:
                r = json.loads(line)
                key = (int(r["scene"]), int(r["view1"]), int(r["view2"]))
                true = float(r["true_rotation_deg"])
                scale = float(r["rotation_angle_deg"]) / true if true > 0 else float("nan")
                pairs[key] = (float(r["rotation_deg"]), true, scale)
            except (ValueError, KeyError, TypeError) as e:
                sys.exit(f"paired_pairs.py: {path}:{n}: not a per-pair record of `host3r train --pairs-out` ({e})")
    if not pairs:
        sys.exit(f"paired_pairs.py: {path}: no pairs")
    return pairs


def median(xs):
    s = sorted(xs)
    n = len(s)
    if n == 0:
        return float("nan")
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def share_under(xs, limit=15.0):
    return 100.0 * sum(1 for x in xs if x < limit) / len(xs) if xs else float("nan")


def stats(err, near, scale):
    close = [e for e, c in zip(err, near) if c]
    return {"all_median_deg": median(err), "all_under_15": share_under(err),
            "le60_median_deg": median(close), "le60_under_15": share_under(close),
            "all_scale": median([x for x in scale if x == x])}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("baseline")
    ap.add_argument("variant")
    ap.add_argument("--name", default="")
    ap.add_argument("--resamples", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--json-out", default="")
    a = ap.parse_args()
    if a.resamples < 100:
        sys.exit("paired_pairs.py: --resamples must be >= 100")
    base, var = load(a.baseline), load(a.variant)
    if set(base) != set(var):
        only_b, only_v = len(set(base) - set(var)), len(set(var) - set(base))
        sys.exit(f"paired_pairs.py: {a.baseline} and {a.variant} hold different pairs ({only_b} only in the first, "
                 f"{only_v} only in the second): measure both with the same --val, run.val_pairs and run.val_seed")
    keys = sorted(base)
    e0 = [base[k][0] for k in keys]
    e1 = [var[k][0] for k in keys]
    near = [base[k][1] <= 60.0 for k in keys]
    c0 = [base[k][2] for k in keys]
    c1 = [var[k][2] for k in keys]
    s0, s1 = stats(e0, near, c0), stats(e1, near, c1)
    diff = {k: s1[k] - s0[k] for k in s0}
    rng = random.Random(a.seed)
    n = len(keys)
    boot = {k: [] for k in s0}
    for _ in range(a.resamples):
        idx = [rng.randrange(n) for _ in range(n)]
        nr = [near[i] for i in idx]
        b0 = stats([e0[i] for i in idx], nr, [c0[i] for i in idx])
        b1 = stats([e1[i] for i in idx], nr, [c1[i] for i in idx])
        for k in boot:
            boot[k].append(b1[k] - b0[k])
    ci = {}
    for k, v in boot.items():
        v.sort()
        ci[k] = (v[int(0.025 * len(v))], v[min(len(v) - 1, int(0.975 * len(v)))])
    out = {"name": a.name, "pairs": n, "le60_pairs": sum(near), "baseline": s0, "variant": s1, "diff": diff, "ci95": ci}
    if a.json_out:
        with open(a.json_out, "w") as fh:
            fh.write(json.dumps(out) + "\n")
    if a.json:
        print(json.dumps(out))
        return
    cell = lambda k, f=".1f": f"{diff[k]:+{f}} [{ci[k][0]:+{f}}, {ci[k][1]:+{f}}]"
    print(f"| {a.name or a.variant} | {n} ({sum(near)} <= 60) | "
          f"{s1['all_median_deg']:.1f} / {s1['all_under_15']:.1f} / {s1['all_scale']:.2f} | "
          f"{s1['le60_median_deg']:.1f} / {s1['le60_under_15']:.1f} | "
          f"{cell('all_median_deg')} | {cell('all_under_15')} | {cell('le60_median_deg')} | {cell('le60_under_15')} | "
          f"{cell('all_scale', '.2f')} |")


if __name__ == "__main__":
    main()
