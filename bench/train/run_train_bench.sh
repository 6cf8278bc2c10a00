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
. "$here/../tools/side_by_side_env.sh"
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
/usr/bin/python3 "$here/../tools/side_by_side.py" "$out" $backends --time-key median_step_s --pairs-per-s
