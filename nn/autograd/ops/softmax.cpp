// Fused softmax over the last dim; saves its output, dx = y * (dy - sum(dy * y)).
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {

Tensor softmax(const Tensor& x) {
  if (!x.defined() || x.ndim() < 1) throw ShapeError(fmt::format("softmax: input {} needs >= 1 dim", shape_str(x)));
  const int64_t C = x.size(-1);
  const int64_t rows = C ? x.numel() / C : 0;
  const Tensor xc = x.is_contiguous() ? x.detach() : x.detach().contiguous();
  Tensor y = Tensor::empty(x.shape());
  const float* px = xc.data();
  float* py = y.data();
  kernels::parallel_for(rows, C * 4, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const float* in = px + r * C;
      float* o = py + r * C;
      float m = -std::numeric_limits<float>::infinity();
      for (int64_t i = 0; i < C; ++i) m = std::max(m, in[i]);
      float s = 0.0f;
#pragma omp simd reduction(+ : s)
      for (int64_t i = 0; i < C; ++i) {
        o[i] = kernels::fast_exp(in[i] - m);
        s += o[i];
      }
      const float inv = 1.0f / s;
#pragma omp simd
      for (int64_t i = 0; i < C; ++i) o[i] *= inv;
    }
  });
  if (needs_graph({&x})) {
    record(y, OpKind::kSoftmax, {x}, [yd = y.detach(), C, rows](const Tensor& g, InputGrads& grads) {
      const Tensor gc = g.contiguous();
      Tensor gx = Tensor::empty(yd.shape());
      const float* pg = gc.data();
      const float* py = yd.data();
      float* po = gx.data();
      kernels::parallel_for(rows, C * 3, [&](int64_t begin, int64_t end) {
        for (int64_t r = begin; r < end; ++r) {
          const float* gr = pg + r * C;
          const float* yr = py + r * C;
          float dot = 0.0f;
#pragma omp simd reduction(+ : dot)
          for (int64_t i = 0; i < C; ++i) dot += gr[i] * yr[i];
          float* o = po + r * C;
#pragma omp simd
          for (int64_t i = 0; i < C; ++i) o[i] = yr[i] * (gr[i] - dot);
        }
      });
      grads.set(0, std::move(gx));
    });
  }
  return y;
}

}  // namespace host3r::nn
