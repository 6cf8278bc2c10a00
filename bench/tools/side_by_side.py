#!/usr/bin/python3
"""Table of a side-by-side benchmark run (bench/nn_model/run_pointmap_bench.sh,
bench/train/run_train_bench.sh): DIR holds host3r_{set,unset}_BACKEND.json and
torch_{set,unset}.json, one JSON line per round; every figure is the median over rounds.
  side_by_side.py DIR --time-key KEY [--columns k1,k2] [--pairs-per-s] BACKEND...
Prints one row per implementation (time, ratio to PyTorch of the same OPENBLAS_CORETYPE
setting, the named columns), the --compare lines of host3r rows that have them, then the raw
rows as one JSON line."""
import argparse
import json
import os


def merged(path, keys):
    runs = [json.loads(line) for line in open(path) if line.strip().startswith("{")]
    out = dict(runs[0])
    for k in keys:
        out[k] = sorted(r[k] for r in runs)[len(runs) // 2]
    out["round_values"] = [r[keys[0]] for r in runs]
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("backends", nargs="+")
    ap.add_argument("--time-key", required=True)
    ap.add_argument("--columns", default="")
    ap.add_argument("--pairs-per-s", action="store_true", help="add batch / time as pairs/s")
    a = ap.parse_args()
    cols = [c for c in a.columns.split(",") if c]
    keys = [a.time_key] + cols
    head = f"{'OPENBLAS_CORETYPE':<18}{'impl':<26}{'seconds':>9}" + (f"{'pairs/s':>9}" if a.pairs_per_s else "")
    print(head + f"{'/ torch':>9}" + "".join(f"{c:>20}" for c in cols))
    rows = []
    for mode in ("set", "unset"):
        p = os.path.join(a.dir, f"torch_{mode}.json")
        if not os.path.exists(p):
            continue
        ref = merged(p, keys)
        ours = [merged(os.path.join(a.dir, f"host3r_{mode}_{g}.json"), keys) for g in a.backends]
        for r in ours + [ref]:
            name = r["impl"] + (" " + r["gemm"] if "gemm" in r else "")
            line = f"{r['openblas_coretype']:<18}{name:<26}{r[a.time_key]:>9.3f}"
            if a.pairs_per_s:
                line += f"{r['batch'] / r[a.time_key]:>9.1f}"
            line += f"{r[a.time_key] / ref[a.time_key]:>9.2f}" + "".join(f"{r[c]:>20.0f}" for c in cols)
            print(line)
            rows.append(r)
    for r in rows:
        for k, v in r.get("compare", {}).items():
            worst = max(x["max_rel"] for x in v.values())
            print(f"outputs {k}: max relative difference {worst:.2e} ("
                  + ", ".join(f"{f} {x['max_rel']:.1e}" for f, x in v.items()) + ")")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
