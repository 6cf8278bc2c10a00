#!/usr/bin/env bash
# Side-by-side benchmark of the pointmap network, host3r vs PyTorch, same threads, each with
# OPENBLAS_CORETYPE as the environment sets it and unset.
#   bench/nn_model/run_pointmap_bench.sh BUILD_DIR THREADS CONFIG.yaml forward|train [bench args...]
# e.g. run_pointmap_bench.sh build/default 2 configs/model/dust3r_vitl_512_dpt.yaml forward --width 512 --height 384
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$1"; threads="$2"; config="$3"; mode="$4"
shift 4
bin="$build/bench/nn_model/bench_nn_model"
[ -x "$bin" ] || { echo "run_pointmap_bench.sh: $bin not built (target bench_nn_model)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
coretype_env="${OPENBLAS_CORETYPE-}"
for m in set unset; do
  if [ "$m" = set ]; then
    [ -n "$coretype_env" ] || continue
    core=(OPENBLAS_CORETYPE="$coretype_env")
  else
    core=()
  fi
  env -u OPENBLAS_CORETYPE "${core[@]}" "$bin" --config "$config" --mode "$mode" --threads "$threads" \
    --table-out "$out/table.json" "$@"
  env -u OPENBLAS_CORETYPE "${core[@]}" OMP_NUM_THREADS="$threads" /usr/bin/python3 "$here/torch_pointmap_bench.py" \
    --table "$out/table.json" --mode "$mode" --threads "$threads" "$@"
done
