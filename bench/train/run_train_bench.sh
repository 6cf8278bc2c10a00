#!/usr/bin/env bash
# Training step, host3r vs PyTorch, same model / batch / loss / optimiser / threads, each with
# OPENBLAS_CORETYPE as the environment sets it and unset.
#   bench/train/run_train_bench.sh BUILD_DIR THREADS TRAIN_CONFIG.yaml [bench_train args...]
# e.g. bench/train/run_train_bench.sh build/default 2 configs/train/host3r_tiny.yaml --iters 5
# host3r runs once per GEMM backend in HOST3R_BENCH_GEMM (default: avx512 and avx512_bf16 where
# the CPU has them, else openblas), each a row. PyTorch runs at its best settings (as bench/nn):
# OMP_WAIT_POLICY=passive and glibc malloc tunables that keep freed blocks for reuse. All rows
# run alternately HOST3R_BENCH_ROUNDS times (default 1); each figure is the median over rounds.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
[ $# -ge 3 ] || { sed -n '2,9p' "$0" >&2; exit 2; }
build="$1"; threads="$2"; config="$3"
shift 3
bin="$build/bench/train/bench_train"
[ -x "$bin" ] || { echo "run_train_bench.sh: $bin not built (target bench_train)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
coretype_env="${OPENBLAS_CORETYPE-}"
default_backends=openblas
grep -qw avx512f /proc/cpuinfo && default_backends=avx512
grep -qw avx512_bf16 /proc/cpuinfo && default_backends="$default_backends avx512_bf16"
backends="${HOST3R_BENCH_GEMM:-$default_backends}"
torch_env=(OMP_WAIT_POLICY=passive MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=4294967296
           MALLOC_TOP_PAD_=268435456 OMP_NUM_THREADS="$threads")
torch_args=()
for ((i = 1; i <= $#; i++)); do
  case "${!i}" in
    --iters|--warmup) j=$((i + 1)); torch_args+=("${!i}" "${!j}") ;;
  esac
done
for m in set unset; do
  if [ "$m" = set ]; then
    [ -n "$coretype_env" ] || continue
    core=(OPENBLAS_CORETYPE="$coretype_env")
  else
    core=()
  fi
  for round in $(seq "${HOST3R_BENCH_ROUNDS:-1}"); do
    for gemm in $backends; do
      rm -rf "$out/batch"
      env -u OPENBLAS_CORETYPE "${core[@]}" HOST3R_GEMM="$gemm" "$bin" --config "$config" --threads "$threads" \
        --dump "$out/batch" "$@" >> "$out/host3r_${m}_$gemm.json"
    done
    env -u OPENBLAS_CORETYPE "${core[@]}" "${torch_env[@]}" /usr/bin/python3 "$here/torch_train_bench.py" \
      --dump "$out/batch" --threads "$threads" "${torch_args[@]}" >> "$out/torch_$m.json"
  done
done
/usr/bin/python3 - "$out" $backends <<'PY'
import json, os, sys
d, backends = sys.argv[1], sys.argv[2:]
def merged(path):
    runs = [json.loads(line) for line in open(path) if line.strip().startswith("{")]
    out = dict(runs[0])
    out["median_step_s"] = sorted(r["median_step_s"] for r in runs)[len(runs) // 2]
    out["pairs_per_s"] = out["batch"] / out["median_step_s"]
    out["round_medians_s"] = [r["median_step_s"] for r in runs]
    return out
print(f"{'OPENBLAS_CORETYPE':<18}{'impl':<26}{'step s':>9}{'pairs/s':>9}{'/ torch':>9}")
rows = []
for m in ("set", "unset"):
    p = os.path.join(d, f"torch_{m}.json")
    if not os.path.exists(p):
        continue
    ref = merged(p)
    for r in [merged(os.path.join(d, f"host3r_{m}_{g}.json")) for g in backends] + [ref]:
        name = r["impl"] + (" " + r["gemm"] if "gemm" in r else "")
        print(f"{r['openblas_coretype']:<18}{name:<26}{r['median_step_s']:>9.3f}{r['pairs_per_s']:>9.1f}"
              f"{r['median_step_s'] / ref['median_step_s']:>9.2f}")
        rows.append(r)
print(json.dumps(rows))
PY
