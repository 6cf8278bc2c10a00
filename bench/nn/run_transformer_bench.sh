#!/usr/bin/env bash
# Side-by-side benchmark: host3r::nn vs PyTorch on the same stack of DUSt3R-like ViT blocks
# (default: 4 blocks, width 384, 6 heads, 196 tokens per view, 2 views x batch 2 = 4 sequences),
# same thread count, each with OPENBLAS_CORETYPE as the environment sets it and unset.
# PyTorch runs at its best settings: OMP_WAIT_POLICY=passive plus glibc malloc tunables that
# keep freed blocks for reuse instead of returning them to the kernel on every step.
# The machine is shared, so the two run alternately ROUNDS times (HOST3R_BENCH_ROUNDS, default 3)
# and every figure is the median over rounds of each run's median.
# host3r::nn runs once per GEMM backend in HOST3R_BENCH_GEMM (default: avx512, openblas and
# avx512_bf16, those the CPU can run; see nn/autograd/gemm.h), each a row of its own.
#   bench/nn/run_transformer_bench.sh [BUILD_DIR] [THREADS] [extra bench args...]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build/default}"
threads="${2:-$(nproc)}"
shift $(( $# > 2 ? 2 : $# ))
bin="$build/bench/nn/bench_nn_transformer"
[ -x "$bin" ] || { echo "run_transformer_bench.sh: $bin not built (target bench_nn_transformer)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
coretype_env="${OPENBLAS_CORETYPE-}"
default_backends=openblas
grep -qw avx512f /proc/cpuinfo && default_backends="avx512 $default_backends"
grep -qw avx512_bf16 /proc/cpuinfo && default_backends="$default_backends avx512_bf16"
backends="${HOST3R_BENCH_GEMM:-$default_backends}"
torch_env=(OMP_WAIT_POLICY=passive MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=4294967296
           MALLOC_TOP_PAD_=268435456 OMP_NUM_THREADS="$threads")
for mode in set unset; do
  if [ "$mode" = set ]; then
    [ -n "$coretype_env" ] || continue
    core=(OPENBLAS_CORETYPE="$coretype_env")
  else
    core=()
  fi
  for round in $(seq "${HOST3R_BENCH_ROUNDS:-3}"); do
    for gemm in $backends; do
      env -u OPENBLAS_CORETYPE "${core[@]}" HOST3R_GEMM="$gemm" "$bin" --threads "$threads" "$@" >> "$out/nn_${mode}_$gemm.json"
    done
    env -u OPENBLAS_CORETYPE "${core[@]}" "${torch_env[@]}" /usr/bin/python3 "$here/torch_transformer_bench.py" \
      --threads "$threads" "$@" >> "$out/torch_$mode.json"
  done
done
/usr/bin/python3 - "$out" $backends <<'PY'
import glob, json, os, sys
d = sys.argv[1]
backends = sys.argv[2:]
print(f"{'OPENBLAS_CORETYPE':<18}{'impl':<24}{'fwd s':>8}{'step s':>8}{'fwd/torch':>10}{'step/torch':>11}"
      f"{'peak RSS MB':>12}{'RSS over setup MB':>18}{'GEMM share':>11}{'GEMM/peak':>10}{'peak GF/s':>10}")
for mode in ("set", "unset"):
    p = os.path.join(d, f"torch_{mode}.json")
    if not os.path.exists(p):
        continue
    def merged(path):
        runs = [json.loads(line) for line in open(path) if line.strip()]
        out = dict(runs[0])
        for k, v in runs[0].items():
            if isinstance(v, float):
                out[k] = sorted(r[k] for r in runs)[len(runs) // 2]
        out["rounds"] = len(runs)
        out["train_step_s_all"] = [r["train_step_s"] for r in runs]
        out["forward_s_all"] = [r["forward_s"] for r in runs]
        return out
    ref = merged(p)
    ours_all = [merged(os.path.join(d, f"nn_{mode}_{g}.json")) for g in backends]
    for r in ours_all + [ref]:
        is_ours = r is not ref
        print(f"{r['openblas_coretype']:<18}{r['impl'][:23]:<24}{r['forward_s']:>8.3f}{r['train_step_s']:>8.3f}"
              f"{r['forward_s'] / ref['forward_s']:>10.2f}{r['train_step_s'] / ref['train_step_s']:>11.2f}"
              f"{r['peak_rss_mb']:>12.0f}{r['peak_over_setup_mb']:>18.0f}"
              + (f"{r['gemm_share_of_step']:>11.2f}{r['gemm_fraction_of_peak']:>10.2f}{r['sgemm_peak_gflops']:>10.0f}"
                 if is_ours else ""))
    print(json.dumps({"host3r_nn": ours_all, "torch": ref}))
PY
