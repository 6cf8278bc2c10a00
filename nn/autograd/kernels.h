#pragma once
// Internal CPU kernel helpers shared by the op files: static partitioning over the pool, strided
// copies, and branch-free float math that the compiler vectorises (AVX-512 with -march=native).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "nn/autograd/tensor.h"
#include "nn/autograd/threads.h"

namespace host3r::nn::kernels {

// Calls f(begin, end) on static, contiguous chunks of [0, n), one per pool thread, when the work
// (n * cost_per_item) is large enough to pay for the fork; the split depends only on n and the
// thread count, so results are deterministic.
template <typename F>
void parallel_for(int64_t n, int64_t cost_per_item, F&& f) {
  if (n <= 0) return;
  const int threads = num_threads();
  if (threads <= 1 || n == 1 || n * cost_per_item < 32768 || in_parallel()) {
    f(int64_t{0}, n);
    return;
  }
  const int parts = static_cast<int>(std::min<int64_t>(threads, n));
  parallel_parts(parts, [&](int t) {
    const int64_t begin = n * t / parts;
    const int64_t end = n * (t + 1) / parts;
    if (begin < end) f(begin, end);
  });
}

// Collapsed iteration geometry of up to three strided operands over one shape: adjacent dims
// that are contiguous in every operand are merged, so the inner loop is as long as possible.
struct StridedLoop {
  int ndim = 0;
  int64_t shape[kMaxDims];
  int64_t strides[3][kMaxDims];
  int operands = 0;
};
StridedLoop make_loop(const Dims& shape, const Dims* strides[], int operands);

// Visits every element: f(offset0, offset1, offset2, inner_count, inner_stride0, 1, 2) over the
// collapsed outer index space, partitioned statically across threads.
template <typename F>
void for_each_row(const StridedLoop& loop, F&& f) {
  const int nd = loop.ndim;
  const int64_t inner = nd ? loop.shape[nd - 1] : 1;
  int64_t outer = 1;
  for (int i = 0; i + 1 < nd; ++i) outer *= loop.shape[i];
  const int64_t s0 = nd ? loop.strides[0][nd - 1] : 0;
  const int64_t s1 = nd ? loop.strides[1][nd - 1] : 0;
  const int64_t s2 = nd ? loop.strides[2][nd - 1] : 0;
  parallel_for(outer, inner, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      int64_t o0 = 0, o1 = 0, o2 = 0, rem = r;
      for (int i = nd - 2; i >= 0; --i) {
        const int64_t idx = rem % loop.shape[i];
        rem /= loop.shape[i];
        o0 += idx * loop.strides[0][i];
        o1 += idx * loop.strides[1][i];
        o2 += idx * loop.strides[2][i];
      }
      f(o0, o1, o2, inner, s0, s1, s2);
    }
  });
}

// Copies the (possibly strided) tensor src into dst laid out row-major.
void copy_to_contiguous(const Tensor& src, float* dst);
// Copies row-major src into the strided tensor dst.
void copy_from_contiguous(const float* src, const Tensor& dst);

// Result shape of broadcasting a and b; throws ShapeError naming `op`.
Dims broadcast_shapes(const char* op, const Dims& a, const Dims& b);
// Strides of t viewed with shape `target` (0 where broadcast).
Dims broadcast_strides(const Tensor& t, const Dims& target);

// Wraps a negative axis; throws ShapeError when out of range.
int wrap_axis(const char* op, int axis, int ndim);

// ---- float math without branches (vectorisable) ----
inline float fast_exp(float x) {
  // exp(x) = 2^n * exp(r), |r| <= ln2/2, degree-6 polynomial: relative error ~2e-7.
  x = std::min(88.3762626647949f, std::max(-87.3365447505531f, x));
  const float n = std::nearbyint(x * 1.44269504088896341f);
  const float r = (x - n * 0.693359375f) + n * 2.12194440e-4f;
  float p = 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  const int32_t bits = (static_cast<int32_t>(n) + 127) << 23;
  return p * std::bit_cast<float>(bits);
}

// erf with absolute error below 2e-7 (Abramowitz & Stegun 7.1.26 is too coarse near 0, so
// small |x| uses the Taylor series).
inline float fast_erf(float x) {
  const float ax = std::fabs(x);
  const float x2 = x * x;
  // |x| < 0.5: odd series to x^11, error < 1e-8.
  float s = -1.0f / 1320.0f * 1.128379167f;
  s = s * x2 + 1.0f / 216.0f * 1.128379167f;
  s = s * x2 - 1.0f / 42.0f * 1.128379167f;
  s = s * x2 + 0.1f * 1.128379167f;
  s = s * x2 - 1.0f / 3.0f * 1.128379167f;
  s = s * x2 + 1.128379167f;
  const float small = s * x;
  // |x| >= 0.5: A&S 7.1.26 form, absolute error 1.5e-7.
  const float t = 1.0f / (1.0f + 0.3275911f * ax);
  float q = 1.061405429f;
  q = q * t - 1.453152027f;
  q = q * t + 1.421413741f;
  q = q * t - 0.284496736f;
  q = q * t + 0.254829592f;
  const float big = 1.0f - q * t * fast_exp(-x2);
  const float large = std::copysign(big, x);
  return ax < 0.5f ? small : large;
}

inline float fast_tanh(float x) {
  const float e = fast_exp(-2.0f * std::fabs(x));
  const float t = (1.0f - e) / (1.0f + e);
  return std::copysign(t, x);
}

inline float fast_sigmoid(float x) { return 1.0f / (1.0f + fast_exp(-x)); }

}  // namespace host3r::nn::kernels
