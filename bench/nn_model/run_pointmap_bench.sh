#!/usr/bin/env bash
# Side-by-side benchmark of the pointmap network, host3r vs PyTorch, same threads, each with
# OPENBLAS_CORETYPE as the environment sets it and unset.
#   bench/nn_model/run_pointmap_bench.sh BUILD_DIR THREADS CONFIG.yaml forward|decode|train [bench args...]
# e.g. run_pointmap_bench.sh build/default 2 configs/model/dust3r_vitl_512_dpt.yaml forward --width 512 --height 384
# host3r runs once per GEMM backend in HOST3R_BENCH_GEMM (default: avx512 and avx512_bf16 where
# the CPU has them, else openblas; nn/autograd/gemm.h), each a row of its own. PyTorch runs at its
# best settings (as bench/nn): OMP_WAIT_POLICY=passive and glibc malloc tunables that keep freed
# blocks for reuse. The machine is shared, so all rows run alternately HOST3R_BENCH_ROUNDS times
# (default 1) and each figure is the median over rounds of each run's median. In forward mode
# the first host3r run also compares every backend's outputs with the float32 kernel's
# (bench_nn_model --compare). Prints a table (time, ratio to PyTorch, peak RSS) and the raw JSON.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
[ $# -ge 4 ] || { sed -n '2,12p' "$0" >&2; exit 2; }
build="$1"; threads="$2"; config="$3"; mode="$4"
shift 4
bin="$build/bench/nn_model/bench_nn_model"
[ -x "$bin" ] || { echo "run_pointmap_bench.sh: $bin not built (target bench_nn_model)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
coretype_env="${OPENBLAS_CORETYPE-}"
default_backends=openblas
grep -qw avx512f /proc/cpuinfo && default_backends=avx512
grep -qw avx512_bf16 /proc/cpuinfo && default_backends="$default_backends avx512_bf16"
backends="${HOST3R_BENCH_GEMM:-$default_backends}"
torch_env=(OMP_WAIT_POLICY=passive MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=4294967296
           MALLOC_TOP_PAD_=268435456 OMP_NUM_THREADS="$threads")
compare_list="$(echo "$backends openblas" | tr ' ' '\n' | awk '!seen[$0]++' | paste -sd,)"
compared=0
for m in set unset; do
  if [ "$m" = set ]; then
    [ -n "$coretype_env" ] || continue
    core=(OPENBLAS_CORETYPE="$coretype_env")
  else
    core=()
  fi
  for round in $(seq "${HOST3R_BENCH_ROUNDS:-1}"); do
    for gemm in $backends; do
      extra=()
      if [ "$mode" = forward ] && [ "$compared" = 0 ]; then extra=(--compare "$compare_list"); compared=1; fi
      env -u OPENBLAS_CORETYPE "${core[@]}" HOST3R_GEMM="$gemm" "$bin" --config "$config" --mode "$mode" \
        --threads "$threads" --table-out "$out/table.json" "${extra[@]}" "$@" >> "$out/host3r_${m}_$gemm.json"
    done
    env -u OPENBLAS_CORETYPE "${core[@]}" "${torch_env[@]}" /usr/bin/python3 "$here/torch_pointmap_bench.py" \
      --table "$out/table.json" --mode "$mode" --threads "$threads" "$@" >> "$out/torch_$m.json"
  done
done
/usr/bin/python3 - "$out" $backends <<'PY'
import json, os, sys
d, backends = sys.argv[1], sys.argv[2:]
def merged(path):
    runs = [json.loads(line) for line in open(path) if line.strip().startswith("{")]
    out = dict(runs[0])
    for k in ("median_s", "peak_rss_mb", "peak_over_setup_mb"):
        out[k] = sorted(r[k] for r in runs)[len(runs) // 2]
    out["round_medians_s"] = [r["median_s"] for r in runs]
    return out
print(f"{'OPENBLAS_CORETYPE':<18}{'impl':<26}{'median s':>10}{'/ torch':>9}{'peak RSS MB':>13}{'over setup MB':>15}")
rows = []
for m in ("set", "unset"):
    p = os.path.join(d, f"torch_{m}.json")
    if not os.path.exists(p):
        continue
    ref = merged(p)
    ours = [merged(os.path.join(d, f"host3r_{m}_{g}.json")) for g in backends]
    for r in ours + [ref]:
        name = r["impl"] + (" " + r["gemm"] if "gemm" in r else "")
        print(f"{r['openblas_coretype']:<18}{name:<26}{r['median_s']:>10.3f}{r['median_s'] / ref['median_s']:>9.2f}"
              f"{r['peak_rss_mb']:>13.0f}{r['peak_over_setup_mb']:>15.0f}")
        rows.append(r)
for r in rows:
    for k, v in r.get("compare", {}).items():
        worst = max(x["max_rel"] for x in v.values())
        print(f"outputs {k}: max relative difference {worst:.2e} ("
              + ", ".join(f"{f} {x['max_rel']:.1e}" for f, x in v.items()) + ")")
print(json.dumps(rows))
PY
