#!/usr/bin/env bash
# Training step, host3r vs PyTorch, same model / batch / loss / optimiser / threads, each with
# OPENBLAS_CORETYPE as the environment sets it and unset.
#   bench/train/run_train_bench.sh BUILD_DIR THREADS TRAIN_CONFIG.yaml [bench_train args...]
# e.g. bench/train/run_train_bench.sh build/default 2 configs/train/host3r_tiny.yaml --iters 5
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$1"; threads="$2"; config="$3"
shift 3
bin="$build/bench/train/bench_train"
[ -x "$bin" ] || { echo "run_train_bench.sh: $bin not built (target bench_train)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
coretype_env="${OPENBLAS_CORETYPE-}"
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
  env -u OPENBLAS_CORETYPE "${core[@]}" "$bin" --config "$config" --threads "$threads" --dump "$out/batch" "$@"
  env -u OPENBLAS_CORETYPE "${core[@]}" OMP_NUM_THREADS="$threads" /usr/bin/python3 "$here/torch_train_bench.py" \
    --dump "$out/batch" --threads "$threads" "${torch_args[@]}"
done
