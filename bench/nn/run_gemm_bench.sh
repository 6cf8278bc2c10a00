#!/usr/bin/env bash
# GFLOP/s of nn::gemm per backend on the transformer's shapes, with OPENBLAS_CORETYPE as the
# environment sets it and unset (OpenBLAS picks its kernels by it; host3r's kernel ignores it).
#   bench/nn/run_gemm_bench.sh [BUILD_DIR] [THREADS] [--reps R]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build/default}"
threads="${2:-$(nproc)}"
shift $(( $# > 2 ? 2 : $# ))
bin="$build/bench/nn/bench_nn_gemm"
[ -x "$bin" ] || { echo "run_gemm_bench.sh: $bin not built (target bench_nn_gemm)" >&2; exit 2; }
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
if [ -n "${OPENBLAS_CORETYPE-}" ]; then
  "$bin" --threads "$threads" "$@" | grep -v '^{'
fi
env -u OPENBLAS_CORETYPE "$bin" --threads "$threads" "$@" | grep -v '^{'
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
