// Fused layer norm over the last dim. Saves the input, per-row mean and 1/std; the backward is
// the closed form dx = rstd * (dxhat - mean(dxhat) - xhat * mean(dxhat * xhat)), dxhat = dy * w.
#include <fmt/format.h>

#include <cmath>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {

Tensor layer_norm(const Tensor& x, const Tensor& weight, const Tensor& bias, float eps) {
  if (!x.defined() || x.ndim() < 1)
    throw ShapeError(fmt::format("layer_norm: input {} needs >= 1 dim", shape_str(x)));
  const int64_t C = x.size(-1);
  if ((weight.defined() && (weight.ndim() != 1 || weight.size(0) != C)) ||
      (bias.defined() && (bias.ndim() != 1 || bias.size(0) != C)))
    throw ShapeError(fmt::format("layer_norm: input {} with weight {} and bias {} (expected [{}])", x.shape().str(),
                                 shape_str(weight), shape_str(bias), C));
  const Tensor xc = x.is_contiguous() ? x.detach() : x.detach().contiguous();
  const Tensor w = weight.defined() ? weight.detach().contiguous() : Tensor();
  const Tensor b = bias.defined() ? bias.detach().contiguous() : Tensor();
  const int64_t rows = C ? x.numel() / C : 0;
  Tensor out = Tensor::empty(x.shape());
  Tensor stats = Tensor::empty({rows, 2});  // mean, rstd
  const float* px = xc.data();
  const float* pw = w.defined() ? w.data() : nullptr;
  const float* pb = b.defined() ? b.data() : nullptr;
  float* po = out.data();
  float* ps = stats.data();
  kernels::parallel_for(rows, C, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const float* row = px + r * C;
      float s = 0.0f;
#pragma omp simd reduction(+ : s)
      for (int64_t i = 0; i < C; ++i) s += row[i];
      const float mu = s / static_cast<float>(C);
      float v = 0.0f;
#pragma omp simd reduction(+ : v)
      for (int64_t i = 0; i < C; ++i) v += (row[i] - mu) * (row[i] - mu);
      const float rstd = 1.0f / std::sqrt(v / static_cast<float>(C) + eps);
      ps[2 * r] = mu;
      ps[2 * r + 1] = rstd;
      float* o = po + r * C;
#pragma omp simd
      for (int64_t i = 0; i < C; ++i) {
        const float xh = (row[i] - mu) * rstd;
        o[i] = xh * (pw ? pw[i] : 1.0f) + (pb ? pb[i] : 0.0f);
      }
    }
  });
  if (needs_graph({&x, &weight, &bias})) {
    record(out, OpKind::kLayerNorm, {x, weight, bias}, [xc, w, stats, C, rows](const Tensor& g, InputGrads& grads) {
      const Tensor gc = g.contiguous();
      const float* pg = gc.data();
      const float* px = xc.data();
      const float* pw = w.defined() ? w.data() : nullptr;
      const float* ps = stats.data();
      Tensor gx = grads.needed(0) ? Tensor::empty(xc.shape()) : Tensor();
      const bool need_wb = grads.needed(1) || grads.needed(2);
      const int parts = rows * C > 32768 ? num_threads() : 1;
      // Per-thread partial sums for dw/db, added in thread order (deterministic).
      std::vector<float> partial(need_wb ? static_cast<size_t>(parts) * 2 * C : 0, 0.0f);
      const int64_t chunk = (rows + parts - 1) / parts;
      parallel_parts(parts, [&](int t) {
        const int64_t begin = std::min(rows, t * chunk), end = std::min(rows, (t + 1) * chunk);
        float* pdw = need_wb ? partial.data() + static_cast<size_t>(t) * 2 * C : nullptr;
        float* pdb = need_wb ? pdw + C : nullptr;
        for (int64_t r = begin; r < end; ++r) {
          const float* row = px + r * C;
          const float* grow = pg + r * C;
          const float mu = ps[2 * r], rstd = ps[2 * r + 1];
          if (need_wb) {
#pragma omp simd
            for (int64_t i = 0; i < C; ++i) {
              pdw[i] += grow[i] * (row[i] - mu) * rstd;
              pdb[i] += grow[i];
            }
          }
          if (gx.defined()) {
            float s1 = 0.0f, s2 = 0.0f;
#pragma omp simd reduction(+ : s1, s2)
            for (int64_t i = 0; i < C; ++i) {
              const float dxh = grow[i] * (pw ? pw[i] : 1.0f);
              s1 += dxh;
              s2 += dxh * (row[i] - mu) * rstd;
            }
            s1 /= static_cast<float>(C);
            s2 /= static_cast<float>(C);
            float* o = gx.data() + r * C;
#pragma omp simd
            for (int64_t i = 0; i < C; ++i) {
              const float xh = (row[i] - mu) * rstd;
              o[i] = rstd * (grow[i] * (pw ? pw[i] : 1.0f) - s1 - xh * s2);
            }
          }
        }
      });
      if (gx.defined()) grads.set(0, std::move(gx));
      if (need_wb) {
        Tensor gw = Tensor::zeros({C}), gb = Tensor::zeros({C});
        for (int t = 0; t < parts; ++t) {
          const float* pdw = partial.data() + static_cast<size_t>(t) * 2 * C;
          for (int64_t i = 0; i < C; ++i) {
            gw.data()[i] += pdw[i];
            gb.data()[i] += pdw[C + i];
          }
        }
        grads.set(1, std::move(gw));
        grads.set(2, std::move(gb));
      }
    });
  }
  return out;
}

}  // namespace host3r::nn
