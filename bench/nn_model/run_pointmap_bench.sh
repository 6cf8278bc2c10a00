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
. "$here/../tools/side_by_side_env.sh"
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
/usr/bin/python3 "$here/../tools/side_by_side.py" "$out" $backends --time-key median_s --columns peak_rss_mb,peak_over_setup_mb
