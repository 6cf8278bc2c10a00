// 2D convolution (NCHW, square stride/padding, no dilation) by im2col + sgemm per image.
// The backward recomputes the columns instead of keeping them.
#include <fmt/format.h>

#include "nn/autograd/gemm.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/ops/im2col.h"

namespace host3r::nn {
namespace {

// Adds bias[c] to every pixel of channel c for all images of out [B, C, HW].
void add_channel_bias(float* out, const float* bias, int64_t B, int64_t C, int64_t hw) {
  kernels::parallel_for(B * C, hw, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const float bv = bias[r % C];
      float* p = out + r * hw;
#pragma omp simd
      for (int64_t i = 0; i < hw; ++i) p[i] += bv;
    }
  });
}

}  // namespace

Tensor conv2d(const Tensor& x, const Tensor& weight, const Tensor& bias, int64_t stride, int64_t padding) {
  if (!x.defined() || !weight.defined() || x.ndim() != 4 || weight.ndim() != 4 || x.size(1) != weight.size(1) ||
      stride < 1 || padding < 0 || (bias.defined() && (bias.ndim() != 1 || bias.size(0) != weight.size(0))))
    throw ShapeError(fmt::format("conv2d: input {} (expected [B, Cin, H, W]), weight {} (expected [Cout, Cin, kh, kw]), bias {}",
                                 shape_str(x), shape_str(weight), shape_str(bias)));
  const int64_t B = x.size(0), Cin = x.size(1), H = x.size(2), W = x.size(3);
  const int64_t Cout = weight.size(0), kh = weight.size(2), kw = weight.size(3);
  const int64_t Ho = (H + 2 * padding - kh) / stride + 1, Wo = (W + 2 * padding - kw) / stride + 1;
  if (H + 2 * padding < kh || W + 2 * padding < kw)
    throw ShapeError(fmt::format("conv2d: kernel {}x{} larger than padded input {}", kh, kw, x.shape().str()));
  const kernels::ConvGeometry geo{Cin, H, W, kh, kw, stride, padding, Ho, Wo};
  const bool direct = kh == 1 && kw == 1 && stride == 1 && padding == 0;
  const Tensor xc = x.detach().contiguous();
  const Tensor wc = weight.detach().contiguous();
  Tensor out = Tensor::empty({B, Cout, Ho, Wo});
  const int64_t K = geo.rows(), P = geo.cols();
  {
    Tensor col = direct ? Tensor() : Tensor::empty({K, P});
    for (int64_t b = 0; b < B; ++b) {
      const float* img = xc.data() + b * Cin * H * W;
      if (!direct) kernels::im2col(img, geo, col.data());
      gemm(Cout, P, K, 1.0f, MatrixRef{wc.data(), K, false}, MatrixRef{direct ? img : col.data(), P, false}, 0.0f,
           out.data() + b * Cout * P, P);
    }
  }
  if (bias.defined()) {
    const Tensor bc = bias.detach().contiguous();
    add_channel_bias(out.data(), bc.data(), B, Cout, P);
  }
  if (needs_graph({&x, &weight, &bias})) {
    record(out, OpKind::kConv2d, {x, weight, bias}, [xc, wc, geo, B, Cout, direct](const Tensor& g, InputGrads& grads) {
      const Tensor gc = g.contiguous();
      const int64_t K = geo.rows(), P = geo.cols();
      const int64_t img_size = geo.channels * geo.height * geo.width;
      Tensor gx = grads.needed(0) ? Tensor::zeros(xc.shape()) : Tensor();
      Tensor gw = grads.needed(1) ? Tensor::zeros(wc.shape()) : Tensor();
      Tensor col = direct ? Tensor() : Tensor::empty({K, P});
      for (int64_t b = 0; b < B; ++b) {
        const float* gb = gc.data() + b * Cout * P;
        if (gw.defined()) {
          const float* img = xc.data() + b * img_size;
          if (!direct) kernels::im2col(img, geo, col.data());
          gemm(Cout, K, P, 1.0f, MatrixRef{gb, P, false}, MatrixRef{direct ? img : col.data(), P, true}, 1.0f,
               gw.data(), K);
        }
        if (gx.defined()) {
          float* dst = gx.data() + b * img_size;
          if (direct) {
            gemm(K, P, Cout, 1.0f, MatrixRef{wc.data(), K, true}, MatrixRef{gb, P, false}, 0.0f, dst, P);
          } else {
            gemm(K, P, Cout, 1.0f, MatrixRef{wc.data(), K, true}, MatrixRef{gb, P, false}, 0.0f, col.data(), P);
            kernels::col2im_add(col.data(), geo, dst);
          }
        }
      }
      if (gx.defined()) grads.set(0, std::move(gx));
      if (gw.defined()) grads.set(1, std::move(gw));
      if (grads.needed(2)) grads.set(2, kernels::channel_sums(gc));
    });
  }
  return out;
}

}  // namespace host3r::nn
