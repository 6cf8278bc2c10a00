# Sourced by the side-by-side benchmark scripts (bench/nn_model, bench/train) after `threads`
# is set: `backends`, host3r's GEMM backends to run (HOST3R_BENCH_GEMM, default avx512 and
# avx512_bf16 where the CPU has them, else openblas), and `torch_env`, PyTorch's best settings
# on this machine (as bench/nn: passive OpenMP waiting, glibc malloc tunables that keep freed
# blocks for reuse).
default_backends=openblas
grep -qw avx512f /proc/cpuinfo && default_backends=avx512
grep -qw avx512_bf16 /proc/cpuinfo && default_backends="$default_backends avx512_bf16"
backends="${HOST3R_BENCH_GEMM:-$default_backends}"
torch_env=(OMP_WAIT_POLICY=passive MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=4294967296
           MALLOC_TOP_PAD_=268435456 OMP_NUM_THREADS="$threads")
