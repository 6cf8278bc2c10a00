// Fused 2D rotary position embedding (CroCo/DUSt3R RoPE2D layout, see ops.h). The cos/sin
// table [N, D/2] is built once per call and shared with the backward, which rotates by -angle.
#include <fmt/format.h>

#include <cmath>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

struct RopeTable {
  int64_t n = 0, quarter = 0;
  std::vector<float> cos, sin;  // [n][2 * quarter]: y-angles then x-angles
};

// out = rotate(x, sign * angle) for every row; x rows have unit inner stride.
void rotate(const Tensor& x, const RopeTable& t, float sign, float* out) {
  const int64_t B = x.size(0), H = x.size(1), N = x.size(2), D = x.size(3), q = t.quarter;
  const int64_t sb = x.stride(0), sh = x.stride(1), sn = x.stride(2);
  const float* px = x.data();
  kernels::parallel_for(B * H * N, D, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t n = r % N, h = (r / N) % H, b = r / (N * H);
      const float* in = px + b * sb + h * sh + n * sn;
      float* o = out + r * D;
      const float* c = t.cos.data() + n * 2 * q;
      const float* s = t.sin.data() + n * 2 * q;
      for (int half = 0; half < 2; ++half) {
        const float* a = in + half * 2 * q;
        float* oa = o + half * 2 * q;
        const float* ch = c + half * q;
        const float* sh2 = s + half * q;
#pragma omp simd
        for (int64_t j = 0; j < q; ++j) {
          const float sn2 = sign * sh2[j];
          oa[j] = a[j] * ch[j] - a[j + q] * sn2;
          oa[j + q] = a[j + q] * ch[j] + a[j] * sn2;
        }
      }
    }
  });
}

}  // namespace

RopePositions RopePositions::grid(int64_t h, int64_t w) {
  RopePositions p;
  for (int64_t y = 0; y < h; ++y)
    for (int64_t x = 0; x < w; ++x) {
      p.y.push_back(static_cast<int32_t>(y));
      p.x.push_back(static_cast<int32_t>(x));
    }
  return p;
}

Tensor rope2d(const Tensor& x_in, const RopePositions& positions, float base) {
  if (!x_in.defined() || x_in.ndim() != 4 || x_in.size(3) % 4 != 0 || x_in.size(2) != positions.size() ||
      positions.x.size() != positions.y.size())
    throw ShapeError(fmt::format("rope2d: expected x [B, H, N, D] with D % 4 == 0 and N = {} positions; got x {}",
                                 positions.size(), shape_str(x_in)));
  const Tensor x = x_in.stride(-1) == 1 ? x_in.detach() : x_in.detach().contiguous();
  const int64_t N = x.size(2), D = x.size(3);
  auto table = std::make_shared<RopeTable>();
  table->n = N;
  table->quarter = D / 4;
  const int64_t q = table->quarter;
  table->cos.resize(N * 2 * q);
  table->sin.resize(N * 2 * q);
  for (int64_t n = 0; n < N; ++n)
    for (int half = 0; half < 2; ++half)
      for (int64_t j = 0; j < q; ++j) {
        const double inv_freq = std::pow(static_cast<double>(base), -static_cast<double>(j) / static_cast<double>(q));
        const double p = half == 0 ? positions.y[n] : positions.x[n];
        const double a = p * inv_freq;
        table->cos[n * 2 * q + half * q + j] = static_cast<float>(std::cos(a));
        table->sin[n * 2 * q + half * q + j] = static_cast<float>(std::sin(a));
      }
  Tensor out = Tensor::empty(x.shape());
  rotate(x, *table, 1.0f, out.data());
  record(out, OpKind::kRope2d, {x_in}, [table](const Tensor& g, InputGrads& grads) {
    const Tensor gc = g.stride(-1) == 1 ? g : g.contiguous();
    Tensor gx = Tensor::empty(gc.shape());
    rotate(gc, *table, -1.0f, gx.data());
    grads.set(0, std::move(gx));
  });
  return out;
}

}  // namespace host3r::nn
