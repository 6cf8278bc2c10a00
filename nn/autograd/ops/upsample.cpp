// Bilinear resampling of NCHW images with torch.nn.functional.interpolate's source-index
// rules for align_corners true and false. Separable: a horizontal pass into a per-thread buffer
// of H x out_w, then a vectorised vertical blend of its rows; the backward runs the two passes'
// adjoints in the opposite order (vertical scatter of whole rows, then a horizontal scatter).
#include <fmt/format.h>

#include <algorithm>
#include <vector>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

struct Tap {
  int64_t i0, i1;
  float w1;  // weight of i1; i0 gets 1 - w1
};

std::vector<Tap> taps(int64_t in, int64_t out, bool align_corners) {
  std::vector<Tap> t(out);
  for (int64_t d = 0; d < out; ++d) {
    float src;
    if (align_corners) {
      src = out > 1 ? static_cast<float>(d) * static_cast<float>(in - 1) / static_cast<float>(out - 1) : 0.0f;
    } else {
      src = std::max(0.0f, (static_cast<float>(d) + 0.5f) * static_cast<float>(in) / static_cast<float>(out) - 0.5f);
    }
    const int64_t i0 = std::min<int64_t>(static_cast<int64_t>(src), in - 1);
    t[d] = Tap{i0, std::min<int64_t>(i0 + 1, in - 1), src - static_cast<float>(i0)};
  }
  return t;
}

}  // namespace

Tensor upsample_bilinear(const Tensor& x, int64_t out_h, int64_t out_w, bool align_corners) {
  if (!x.defined() || x.ndim() != 4 || out_h < 1 || out_w < 1 || x.size(2) < 1 || x.size(3) < 1)
    throw ShapeError(fmt::format("upsample_bilinear: input {} (expected [B, C, H, W]) to {}x{}", shape_str(x), out_h,
                                 out_w));
  const int64_t planes = x.size(0) * x.size(1), H = x.size(2), W = x.size(3);
  const Tensor xc = x.detach().contiguous();
  auto ty = std::make_shared<std::vector<Tap>>(taps(H, out_h, align_corners));
  auto tx = std::make_shared<std::vector<Tap>>(taps(W, out_w, align_corners));
  Tensor out = Tensor::empty({x.size(0), x.size(1), out_h, out_w});
  const float* pi = xc.data();
  float* po = out.data();
  kernels::parallel_for(planes, out_h * out_w * 4, [&](int64_t begin, int64_t end) {
    std::vector<float> rows(static_cast<size_t>(H * out_w));
    for (int64_t p = begin; p < end; ++p) {
      const float* in = pi + p * H * W;
      float* o = po + p * out_h * out_w;
      for (int64_t y = 0; y < H; ++y) {
        const float* r = in + y * W;
        float* t = rows.data() + y * out_w;
        for (int64_t xx = 0; xx < out_w; ++xx) {
          const Tap b = (*tx)[xx];
          t[xx] = r[b.i0] + b.w1 * (r[b.i1] - r[b.i0]);
        }
      }
      for (int64_t y = 0; y < out_h; ++y) {
        const Tap a = (*ty)[y];
        const float* t0 = rows.data() + a.i0 * out_w;
        const float* t1 = rows.data() + a.i1 * out_w;
        float* oy = o + y * out_w;
        const float w1 = a.w1;
#pragma omp simd
        for (int64_t xx = 0; xx < out_w; ++xx) oy[xx] = t0[xx] + w1 * (t1[xx] - t0[xx]);
      }
    }
  });
  record(out, OpKind::kUpsampleBilinear, {x}, [ty, tx, xs = x.shape()](const Tensor& g, InputGrads& grads) {
    const Tensor gc = g.contiguous();
    const int64_t planes = xs[0] * xs[1], H = xs[2], W = xs[3];
    const int64_t oh = static_cast<int64_t>(ty->size()), ow = static_cast<int64_t>(tx->size());
    Tensor gx = Tensor::zeros(xs);
    const float* pg = gc.data();
    float* px = gx.data();
    kernels::parallel_for(planes, oh * ow * 4, [&](int64_t begin, int64_t end) {
      std::vector<float> rows(static_cast<size_t>(H * ow));
      for (int64_t p = begin; p < end; ++p) {
        const float* gp = pg + p * oh * ow;
        float* d = px + p * H * W;
        std::fill(rows.begin(), rows.end(), 0.0f);
        for (int64_t y = 0; y < oh; ++y) {
          const Tap a = (*ty)[y];
          float* t0 = rows.data() + a.i0 * ow;
          float* t1 = rows.data() + a.i1 * ow;
          const float* gy = gp + y * ow;
          const float w1 = a.w1, w0 = 1.0f - a.w1;
#pragma omp simd
          for (int64_t xx = 0; xx < ow; ++xx) t0[xx] += w0 * gy[xx];
#pragma omp simd
          for (int64_t xx = 0; xx < ow; ++xx) t1[xx] += w1 * gy[xx];
        }
        for (int64_t y = 0; y < H; ++y) {
          const float* t = rows.data() + y * ow;
          float* dy = d + y * W;
          for (int64_t xx = 0; xx < ow; ++xx) {
            const Tap b = (*tx)[xx];
            dy[b.i0] += (1.0f - b.w1) * t[xx];
            dy[b.i1] += b.w1 * t[xx];
          }
        }
      }
    });
    grads.set(0, std::move(gx));
  });
  return out;
}

}  // namespace host3r::nn
