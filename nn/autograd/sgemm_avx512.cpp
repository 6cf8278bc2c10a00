#include "nn/autograd/sgemm_avx512.h"

#include <immintrin.h>

namespace host3r::nn::detail {
namespace {

constexpr int64_t kMr = kSgemmMr;
constexpr int64_t kNr = kSgemmNr;
// kc 256: a packed 32-column B strip (32 KiB float32) stays in the 48 KiB L1 while the A strips
// of a block (392 x 256 floats, 392 KiB) stream from the 1 MiB L2; a 256 x 1536 B block (1.5 MiB)
// lives in L3. Measured on the AMD EPYC (Zen 5) this was written on; see nn/autograd/README.md.
constexpr int64_t kKc = 256;
constexpr int64_t kMc = 392;
constexpr int64_t kNc = 1536;
static_assert(kMc % kMr == 0 && kNc % kNr == 0 && kKc % 2 == 0);

constexpr int64_t min64(int64_t a, int64_t b) { return a < b ? a : b; }
constexpr int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }
constexpr int64_t round_up(int64_t a, int64_t b) { return ceil_div(a, b) * b; }

// Block size for extent: ceil(extent / cap) nearly equal blocks, each a multiple of unit.
int64_t balanced_block(int64_t extent, int64_t cap, int64_t unit) {
  return min64(cap, round_up(ceil_div(extent, ceil_div(extent, cap)), unit));
}

__mmask16 lane_mask(int64_t lanes) {
  return lanes >= 16 ? __mmask16(0xFFFF) : lanes <= 0 ? __mmask16(0) : __mmask16((1u << lanes) - 1u);
}

// Stores alpha * acc + beta * C for `rows` rows and the lanes of m0 / m1.
template <int R>
inline void store_tile(const __m512 (&acc0)[R], const __m512 (&acc1)[R], float* c, int64_t ldc, float alpha,
                       float beta, __mmask16 m0, __mmask16 m1) {
  const __m512 va = _mm512_set1_ps(alpha);
  const __m512 vb = _mm512_set1_ps(beta);
#pragma GCC unroll 14
  for (int r = 0; r < R; ++r) {
    float* row = c + r * ldc;
    __m512 x0 = _mm512_mul_ps(acc0[r], va);
    __m512 x1 = _mm512_mul_ps(acc1[r], va);
    if (beta != 0.0f) {
      x0 = _mm512_fmadd_ps(vb, _mm512_maskz_loadu_ps(m0, row), x0);
      x1 = _mm512_fmadd_ps(vb, _mm512_maskz_loadu_ps(m1, row + 16), x1);
    }
    _mm512_mask_storeu_ps(row, m0, x0);
    _mm512_mask_storeu_ps(row + 16, m1, x1);
  }
}

// ---------------------------------------------------------------- float32

// A strip: pa[p * kMr + r] = op(A)[r][p]; B strip: pb[p * kNr + c] = op(B)[p][c].
template <int R>
void kernel_f32(int64_t kc, const float* __restrict pa, const float* __restrict pb, float* c, int64_t ldc,
                float alpha, float beta, __mmask16 m0, __mmask16 m1) {
  __m512 acc0[R], acc1[R];
#pragma GCC unroll 14
  for (int r = 0; r < R; ++r) acc0[r] = acc1[r] = _mm512_setzero_ps();
  for (int64_t p = 0; p < kc; ++p) {
    const __m512 b0 = _mm512_load_ps(pb);
    const __m512 b1 = _mm512_load_ps(pb + 16);
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) {
      const __m512 av = _mm512_set1_ps(pa[r]);
      acc0[r] = _mm512_fmadd_ps(av, b0, acc0[r]);
      acc1[r] = _mm512_fmadd_ps(av, b1, acc1[r]);
    }
    pa += kMr;
    pb += kNr;
  }
  store_tile<R>(acc0, acc1, c, ldc, alpha, beta, m0, m1);
}

// The unmasked unpack / shuffle intrinsics of GCC 12 start from _mm512_undefined_*, which
// -Wuninitialized reports; the all-lanes maskz forms compile to the same instructions.
constexpr __mmask16 kAll16 = 0xFFFF;
constexpr __mmask8 kAll8 = 0xFF;
constexpr __mmask16 kMrMask = (1u << kMr) - 1u;

// Forced inline, unrolled and indexed by constants only, so that the 16 rows stay in registers
// (with a call and run-time indices the rows went through the stack: packing took 12% of a
// training step).
#define HOST3R_SGEMM_INLINE inline __attribute__((always_inline))

// In-place transpose of a 16 x 16 block of 32-bit words: r[i] lane j <-> r[j] lane i.
HOST3R_SGEMM_INLINE void transpose16(__m512 (&r)[16]) {
  __m512 t[16];
#pragma GCC unroll 8
  for (int i = 0; i < 16; i += 2) {
    t[i] = _mm512_maskz_unpacklo_ps(kAll16, r[i], r[i + 1]);
    t[i + 1] = _mm512_maskz_unpackhi_ps(kAll16, r[i], r[i + 1]);
  }
  auto pd = [](__m512 x) { return _mm512_castps_pd(x); };
#pragma GCC unroll 4
  for (int i = 0; i < 16; i += 4) {
    r[i] = _mm512_castpd_ps(_mm512_maskz_unpacklo_pd(kAll8, pd(t[i]), pd(t[i + 2])));
    r[i + 1] = _mm512_castpd_ps(_mm512_maskz_unpackhi_pd(kAll8, pd(t[i]), pd(t[i + 2])));
    r[i + 2] = _mm512_castpd_ps(_mm512_maskz_unpacklo_pd(kAll8, pd(t[i + 1]), pd(t[i + 3])));
    r[i + 3] = _mm512_castpd_ps(_mm512_maskz_unpackhi_pd(kAll8, pd(t[i + 1]), pd(t[i + 3])));
  }
  // r[4q + e] now holds, in 128-bit lane L, column 4L + e of rows 4q..4q+3: gather the lanes.
#pragma GCC unroll 4
  for (int e = 0; e < 4; ++e) {
    const __m512 a = _mm512_maskz_shuffle_f32x4(kAll16, r[e], r[4 + e], 0x44);  // lanes 0, 1
    const __m512 b = _mm512_maskz_shuffle_f32x4(kAll16, r[8 + e], r[12 + e], 0x44);
    const __m512 c = _mm512_maskz_shuffle_f32x4(kAll16, r[e], r[4 + e], 0xEE);  // lanes 2, 3
    const __m512 d = _mm512_maskz_shuffle_f32x4(kAll16, r[8 + e], r[12 + e], 0xEE);
    t[e] = _mm512_maskz_shuffle_f32x4(kAll16, a, b, 0x88);
    t[4 + e] = _mm512_maskz_shuffle_f32x4(kAll16, a, b, 0xDD);
    t[8 + e] = _mm512_maskz_shuffle_f32x4(kAll16, c, d, 0x88);
    t[12 + e] = _mm512_maskz_shuffle_f32x4(kAll16, c, d, 0xDD);
  }
#pragma GCC unroll 16
  for (int i = 0; i < 16; ++i) r[i] = t[i];
}

// Loads 16 consecutive floats of each of `rows` rows (ld apart, the first `lanes` of each; the
// rest and rows >= `rows` are zero) and transposes them: r[j] lane i = src[i * ld + j].
HOST3R_SGEMM_INLINE void load_transposed(const float* src, int64_t ld, int64_t rows, int64_t lanes,
                                         __m512 (&r)[16]) {
  const __mmask16 m = lane_mask(lanes);
#pragma GCC unroll 16
  for (int i = 0; i < 16; ++i) r[i] = _mm512_maskz_loadu_ps(i < rows ? m : 0, i < rows ? src + i * ld : src);
  transpose16(r);
}

void pack_a_f32(const SgemmArgs& g, int64_t i0, int64_t mc, int64_t p0, int64_t kc, float* dst) {
  for (int64_t s = 0; s < mc; s += kMr) {
    const int64_t rows = min64(kMr, mc - s);
    float* d = dst + s * kc;
    if (g.trans_a) {
      const __mmask16 m = lane_mask(rows);
      for (int64_t p = 0; p < kc; ++p)
        _mm512_mask_storeu_ps(d + p * kMr, kMrMask, _mm512_maskz_loadu_ps(m, g.a + (p0 + p) * g.lda + i0 + s));
      continue;
    }
    __m512 r[16];
    for (int64_t p = 0; p < kc; p += 16) {
      load_transposed(g.a + (i0 + s) * g.lda + p0 + p, g.lda, rows, kc - p, r);
#pragma GCC unroll 16
      for (int j = 0; j < 16; ++j)
        if (j < kc - p) _mm512_mask_storeu_ps(d + (p + j) * kMr, kMrMask, r[j]);
    }
  }
}

void pack_b_f32(const SgemmArgs& g, int64_t j0, int64_t nc, int64_t p0, int64_t kc, float* dst) {
  for (int64_t t = 0; t < nc; t += kNr) {
    const int64_t cols = min64(kNr, nc - t);
    float* d = dst + t * kc;
    if (!g.trans_b) {
      const __mmask16 m0 = lane_mask(cols), m1 = lane_mask(cols - 16);
      for (int64_t p = 0; p < kc; ++p) {
        const float* src = g.b + (p0 + p) * g.ldb + j0 + t;
        _mm512_store_ps(d + p * kNr, _mm512_maskz_loadu_ps(m0, src));
        _mm512_store_ps(d + p * kNr + 16, _mm512_maskz_loadu_ps(m1, src + 16));
      }
      continue;
    }
    // op(B)[p][j] = b[j * ldb + p]: transpose 16 x 16 blocks of the stored rows.
    __m512 r[16];
    for (int64_t h = 0; h < kNr; h += 16)
      for (int64_t p = 0; p < kc; p += 16) {
        load_transposed(g.b + (j0 + t + h) * g.ldb + p0 + p, g.ldb, cols - h, kc - p, r);
#pragma GCC unroll 16
        for (int j = 0; j < 16; ++j)
          if (j < kc - p) _mm512_store_ps(d + (p + j) * kNr + h, r[j]);
      }
  }
}

struct F32 {
  using Elem = float;
  static constexpr int64_t kUnit = 1;  // k granularity of a block
  static void pack_a(const SgemmArgs& g, int64_t i0, int64_t mc, int64_t p0, int64_t kc, Elem* dst) {
    pack_a_f32(g, i0, mc, p0, kc, dst);
  }
  static void pack_b(const SgemmArgs& g, int64_t j0, int64_t nc, int64_t p0, int64_t kc, Elem* dst) {
    pack_b_f32(g, j0, nc, p0, kc, dst);
  }
  // Packed length of kc values of k, in elements per strip row / column.
  static int64_t packed_k(int64_t kc) { return kc; }
  static void kernel(int rows, int64_t kc, const Elem* pa, const Elem* pb, float* c, int64_t ldc, float alpha,
                     float beta, __mmask16 m0, __mmask16 m1);
};

#define HOST3R_SGEMM_ROWS_SWITCH(KERNEL, ...) \
  switch (rows) {                             \
    case 1: KERNEL<1>(__VA_ARGS__); break;    \
    case 2: KERNEL<2>(__VA_ARGS__); break;    \
    case 3: KERNEL<3>(__VA_ARGS__); break;    \
    case 4: KERNEL<4>(__VA_ARGS__); break;    \
    case 5: KERNEL<5>(__VA_ARGS__); break;    \
    case 6: KERNEL<6>(__VA_ARGS__); break;    \
    case 7: KERNEL<7>(__VA_ARGS__); break;    \
    case 8: KERNEL<8>(__VA_ARGS__); break;    \
    case 9: KERNEL<9>(__VA_ARGS__); break;    \
    case 10: KERNEL<10>(__VA_ARGS__); break;  \
    case 11: KERNEL<11>(__VA_ARGS__); break;  \
    case 12: KERNEL<12>(__VA_ARGS__); break;  \
    case 13: KERNEL<13>(__VA_ARGS__); break;  \
    default: KERNEL<14>(__VA_ARGS__); break;  \
  }
static_assert(kMr == 14, "HOST3R_SGEMM_ROWS_SWITCH lists 1..14 rows");

void F32::kernel(int rows, int64_t kc, const float* pa, const float* pb, float* c, int64_t ldc, float alpha,
                 float beta, __mmask16 m0, __mmask16 m1) {
  HOST3R_SGEMM_ROWS_SWITCH(kernel_f32, kc, pa, pb, c, ldc, alpha, beta, m0, m1)
}

// ---------------------------------------------------------------- bfloat16 inputs

#pragma GCC push_options
#pragma GCC target("avx512bf16,avx512bw")

// k is packed in pairs: A strip: pa[(q * kMr + r) * 2 + e] = op(A)[r][2q + e]; B strip:
// pb[(q * kNr + c) * 2 + e] = op(B)[2q + e][c]; an odd kc is padded with a zero row.
template <int R>
void kernel_bf16(int64_t kc2, const uint16_t* __restrict pa, const uint16_t* __restrict pb, float* c, int64_t ldc,
                 float alpha, float beta, __mmask16 m0, __mmask16 m1) {
  __m512 acc0[R], acc1[R];
#pragma GCC unroll 14
  for (int r = 0; r < R; ++r) acc0[r] = acc1[r] = _mm512_setzero_ps();
  const uint32_t* pa32 = reinterpret_cast<const uint32_t*>(pa);
  for (int64_t q = 0; q < kc2; ++q) {
    const __m512bh b0 = (__m512bh)_mm512_load_si512(pb);
    const __m512bh b1 = (__m512bh)_mm512_load_si512(pb + 32);
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) {
      const __m512bh av = (__m512bh)_mm512_set1_epi32(static_cast<int>(pa32[r]));
      acc0[r] = _mm512_dpbf16_ps(acc0[r], av, b0);
      acc1[r] = _mm512_dpbf16_ps(acc1[r], av, b1);
    }
    pa32 += kMr;
    pb += 2 * kNr;
  }
  store_tile<R>(acc0, acc1, c, ldc, alpha, beta, m0, m1);
}

// Rounds 32 floats (lo: elements 0..15, hi: 16..31) to bfloat16, nearest even (denormals
// flush to zero), kept in order: 32-bit word q holds elements 2q (low half) and 2q + 1.
HOST3R_SGEMM_INLINE __m512 to_bf16_words(__m512 lo, __m512 hi) { return (__m512)_mm512_cvtne2ps_pbh(hi, lo); }

// As to_bf16_words, but word q holds x0[q] (low half) and x1[q].
HOST3R_SGEMM_INLINE __m512 to_bf16_pairs(__m512 x0, __m512 x1) {
  const __m512i interleave = _mm512_set_epi16(31, 15, 30, 14, 29, 13, 28, 12, 27, 11, 26, 10, 25, 9, 24, 8, 23, 7,
                                              22, 6, 21, 5, 20, 4, 19, 3, 18, 2, 17, 1, 16, 0);
  return (__m512)_mm512_permutexvar_epi16(interleave, (__m512i)to_bf16_words(x0, x1));
}

// 16 pairs of k (32 floats, the first `lanes` of them; the rest zero) of each of `rows` rows,
// as bf16 words, transposed: r[j] lane i = pair j of row i.
HOST3R_SGEMM_INLINE void load_pairs_transposed(const float* src, int64_t ld, int64_t rows, int64_t lanes,
                                               __m512 (&r)[16]) {
  const __mmask16 m0 = lane_mask(lanes), m1 = lane_mask(lanes - 16);
#pragma GCC unroll 16
  for (int i = 0; i < 16; ++i) {
    const float* row = i < rows ? src + i * ld : src;
    r[i] = to_bf16_words(_mm512_maskz_loadu_ps(i < rows ? m0 : 0, row), _mm512_maskz_loadu_ps(i < rows ? m1 : 0, row + 16));
  }
  transpose16(r);
}

void pack_a_bf16(const SgemmArgs& g, int64_t i0, int64_t mc, int64_t p0, int64_t kc, uint16_t* dst) {
  const int64_t kc2 = ceil_div(kc, 2);
  for (int64_t s = 0; s < mc; s += kMr) {
    const int64_t rows = min64(kMr, mc - s);
    float* d = reinterpret_cast<float*>(dst + s * kc2 * 2);  // one 32-bit word per (pair, row)
    if (g.trans_a) {
      const __mmask16 m = lane_mask(rows);
      for (int64_t q = 0; q < kc2; ++q) {
        const float* r0 = g.a + (p0 + 2 * q) * g.lda + i0 + s;
        const __m512 x1 = 2 * q + 1 < kc ? _mm512_maskz_loadu_ps(m, r0 + g.lda) : _mm512_setzero_ps();
        _mm512_mask_storeu_ps(d + q * kMr, kMrMask, to_bf16_pairs(_mm512_maskz_loadu_ps(m, r0), x1));
      }
      continue;
    }
    __m512 r[16];
    for (int64_t q = 0; q < kc2; q += 16) {
      load_pairs_transposed(g.a + (i0 + s) * g.lda + p0 + 2 * q, g.lda, rows, kc - 2 * q, r);
#pragma GCC unroll 16
      for (int j = 0; j < 16; ++j)
        if (j < kc2 - q) _mm512_mask_storeu_ps(d + (q + j) * kMr, kMrMask, r[j]);
    }
  }
}

void pack_b_bf16(const SgemmArgs& g, int64_t j0, int64_t nc, int64_t p0, int64_t kc, uint16_t* dst) {
  const int64_t kc2 = ceil_div(kc, 2);
  for (int64_t t = 0; t < nc; t += kNr) {
    const int64_t cols = min64(kNr, nc - t);
    float* d = reinterpret_cast<float*>(dst + t * kc2 * 2);  // one 32-bit word per (pair, column)
    if (!g.trans_b) {
      for (int64_t q = 0; q < kc2; ++q)
        for (int64_t h = 0; h < kNr; h += 16) {
          const __mmask16 m = lane_mask(cols - h);
          const float* r0 = g.b + (p0 + 2 * q) * g.ldb + j0 + t + h;
          const __m512 x1 = 2 * q + 1 < kc ? _mm512_maskz_loadu_ps(m, r0 + g.ldb) : _mm512_setzero_ps();
          _mm512_store_ps(d + q * kNr + h, to_bf16_pairs(_mm512_maskz_loadu_ps(m, r0), x1));
        }
      continue;
    }
    __m512 r[16];
    for (int64_t h = 0; h < kNr; h += 16)
      for (int64_t q = 0; q < kc2; q += 16) {
        load_pairs_transposed(g.b + (j0 + t + h) * g.ldb + p0 + 2 * q, g.ldb, cols - h, kc - 2 * q, r);
#pragma GCC unroll 16
        for (int j = 0; j < 16; ++j)
          if (j < kc2 - q) _mm512_store_ps(d + (q + j) * kNr + h, r[j]);
      }
  }
}

void kernel_bf16_rows(int rows, int64_t kc, const uint16_t* pa, const uint16_t* pb, float* c, int64_t ldc,
                      float alpha, float beta, __mmask16 m0, __mmask16 m1) {
  const int64_t kc2 = ceil_div(kc, 2);
  HOST3R_SGEMM_ROWS_SWITCH(kernel_bf16, kc2, pa, pb, c, ldc, alpha, beta, m0, m1)
}

#pragma GCC pop_options

struct Bf16 {
  using Elem = uint16_t;
  static constexpr int64_t kUnit = 2;
  static void pack_a(const SgemmArgs& g, int64_t i0, int64_t mc, int64_t p0, int64_t kc, Elem* dst) {
    pack_a_bf16(g, i0, mc, p0, kc, dst);
  }
  static void pack_b(const SgemmArgs& g, int64_t j0, int64_t nc, int64_t p0, int64_t kc, Elem* dst) {
    pack_b_bf16(g, j0, nc, p0, kc, dst);
  }
  static int64_t packed_k(int64_t kc) { return round_up(kc, 2); }
  static void kernel(int rows, int64_t kc, const Elem* pa, const Elem* pb, float* c, int64_t ldc, float alpha,
                     float beta, __mmask16 m0, __mmask16 m1) {
    kernel_bf16_rows(rows, kc, pa, pb, c, ldc, alpha, beta, m0, m1);
  }
};

// Loop nest jc (NC columns) > pc (KC of k, pack B) > ic (MC rows, pack A) > jr (a B strip,
// kept in L1) > ir (A strips from L2).
template <typename K>
void run(const SgemmArgs& g, void* workspace) {
  using Elem = typename K::Elem;
  Elem* pack_a = static_cast<Elem*>(workspace);
  Elem* pack_b = pack_a + kMc * kKc;
  const int64_t nc_blk = balanced_block(g.n, kNc, kNr);
  const int64_t kc_blk = balanced_block(g.k, kKc, K::kUnit);
  const int64_t mc_blk = balanced_block(g.m, kMc, kMr);
  for (int64_t jc = 0; jc < g.n; jc += nc_blk) {
    const int64_t nc = min64(nc_blk, g.n - jc);
    for (int64_t pc = 0; pc < g.k; pc += kc_blk) {
      const int64_t kc = min64(kc_blk, g.k - pc);
      const int64_t kp = K::packed_k(kc);
      const float beta = pc == 0 ? g.beta : 1.0f;
      K::pack_b(g, jc, nc, pc, kc, pack_b);
      for (int64_t ic = 0; ic < g.m; ic += mc_blk) {
        const int64_t mc = min64(mc_blk, g.m - ic);
        K::pack_a(g, ic, mc, pc, kc, pack_a);
        for (int64_t jr = 0; jr < nc; jr += kNr) {
          const __mmask16 m0 = lane_mask(nc - jr), m1 = lane_mask(nc - jr - 16);
          const Elem* pb = pack_b + jr * kp;
          for (int64_t ir = 0; ir < mc; ir += kMr) {
            const int rows = static_cast<int>(min64(kMr, mc - ir));
            K::kernel(rows, kc, pack_a + ir * kp, pb, g.c + (ic + ir) * g.ldc + jc + jr, g.ldc, g.alpha, beta, m0,
                      m1);
          }
        }
      }
    }
  }
}

}  // namespace

std::size_t sgemm_avx512_workspace_bytes() { return sizeof(float) * (kMc + kNc) * kKc; }

void sgemm_avx512(const SgemmArgs& args, void* workspace) { run<F32>(args, workspace); }

void sgemm_avx512_bf16(const SgemmArgs& args, void* workspace) { run<Bf16>(args, workspace); }

}  // namespace host3r::nn::detail
