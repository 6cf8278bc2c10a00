#pragma once
// Row-major sgemm on OpenBLAS: C[M,N] = alpha * op(A) op(B) + beta * C, where a matrix is given
// by pointer, row stride (ld) and a transpose flag. Counts FLOPs and time of top-level calls
// for the benchmark's GEMM-rate report.
#include <cstdint>

namespace host3r::nn {

struct MatrixRef {
  const float* data;
  int64_t ld;     // elements between consecutive rows of the stored matrix
  bool trans;     // use the stored matrix transposed
};

void gemm(int64_t m, int64_t n, int64_t k, float alpha, MatrixRef a, MatrixRef b, float beta,
          float* c, int64_t ldc);

struct GemmStats {
  double flops = 0.0;
  double seconds = 0.0;
  int64_t calls = 0;
};
// Statistics are gathered only while enabled (off by default; not inside pool jobs).
void gemm_stats_enable(bool on);
GemmStats gemm_stats();
void gemm_stats_reset();

}  // namespace host3r::nn
