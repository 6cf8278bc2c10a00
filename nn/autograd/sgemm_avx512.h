#pragma once
// host3r's own single-threaded row-major sgemm for AVX-512F, and a variant with bfloat16 inputs
// for AVX512_BF16 (vdpbf16ps), both computing C[M,N] = alpha * op(A) op(B) + beta * C.
// Internal to nn/autograd: nn::gemm (gemm.h) checks the CPU (cpuid) and splits work over threads
// before calling these; nothing else should call them.
//
// Design (after Goto & van de Geijn, "Anatomy of high-performance matrix multiplication", 2008,
// and the BLIS loop structure): op(B) is packed in KC x NC blocks of 32-column strips, op(A) in
// MC x KC blocks of 14-row strips (zero-padded at the edges, any transpose and row stride), and a
// 14 x 32 register-tile microkernel (28 zmm accumulators, embedded-broadcast FMAs) walks the
// strips; partial tiles use masked loads and stores. Each C element sums k in the same order
// whatever M, N, the tile position or the thread split, so results do not depend on how a caller
// splits rows or columns.
//
// The .cpp is compiled with AVX-512 flags (and the bf16 parts carry a target attribute), so it
// includes only <immintrin.h> and C headers: an inline or template function shared with other
// translation units and compiled there with AVX-512 could be the copy the linker keeps, and would
// then fault on a CPU without AVX-512.
#include <cstddef>
#include <cstdint>

namespace host3r::nn::detail {

// A trivial aggregate (no member initialisers), so that no constructor is compiled in the
// AVX-512 translation unit.
struct SgemmArgs {
  int64_t m, n, k;  // m, n, k >= 1
  float alpha;
  const float* a;
  int64_t lda;  // row stride of the stored A (M x K, or K x M when trans_a)
  bool trans_a;
  const float* b;
  int64_t ldb;  // row stride of the stored B (K x N, or N x K when trans_b)
  bool trans_b;
  float beta;  // beta == 0: C is written without being read (NaNs in C do not propagate)
  float* c;
  int64_t ldc;
};

// Register tile: row splits in multiples of kSgemmMr and column splits in multiples of
// kSgemmNr avoid partial tiles inside a split.
inline constexpr int64_t kSgemmMr = 14;
inline constexpr int64_t kSgemmNr = 32;

// Bytes of workspace one call needs (either variant); the pointer passed must be 64-byte aligned.
std::size_t sgemm_avx512_workspace_bytes();

// float32 throughout. Requires a CPU with avx512f and fma.
void sgemm_avx512(const SgemmArgs& args, void* workspace);

// A and B are rounded to bfloat16 (round to nearest even) while packed; the products are exact
// in float32 and are accumulated in float32, so |C - C_exact| <= (2^-7 + 2^-16) sum_k |a b|
// plus the float32 kernel's bound. Denormal inputs flush to zero. Requires avx512f and avx512_bf16.
void sgemm_avx512_bf16(const SgemmArgs& args, void* workspace);

}  // namespace host3r::nn::detail
