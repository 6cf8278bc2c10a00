// Transposed 2D convolution (the data-gradient of conv2d): sgemm to columns, then col2im.
#include <fmt/format.h>

#include "nn/autograd/gemm.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/ops/im2col.h"

namespace host3r::nn {

Tensor conv_transpose2d(const Tensor& x, const Tensor& weight, const Tensor& bias, int64_t stride, int64_t padding) {
  if (!x.defined() || !weight.defined() || x.ndim() != 4 || weight.ndim() != 4 || x.size(1) != weight.size(0) ||
      stride < 1 || padding < 0 || (bias.defined() && (bias.ndim() != 1 || bias.size(0) != weight.size(1))))
    throw ShapeError(fmt::format(
        "conv_transpose2d: input {} (expected [B, Cin, H, W]), weight {} (expected [Cin, Cout, kh, kw]), bias {}",
        shape_str(x), shape_str(weight), shape_str(bias)));
  const int64_t B = x.size(0), Cin = x.size(1), H = x.size(2), W = x.size(3);
  const int64_t Cout = weight.size(1), kh = weight.size(2), kw = weight.size(3);
  const int64_t Ho = (H - 1) * stride - 2 * padding + kh, Wo = (W - 1) * stride - 2 * padding + kw;
  if (Ho <= 0 || Wo <= 0)
    throw ShapeError(fmt::format("conv_transpose2d: empty output for input {} and weight {}", x.shape().str(),
                                 weight.shape().str()));
  // Column geometry of the equivalent conv on the output image.
  const kernels::ConvGeometry geo{Cout, Ho, Wo, kh, kw, stride, padding, H, W};
  const Tensor xc = x.detach().contiguous();
  const Tensor wc = weight.detach().contiguous();
  const int64_t K = geo.rows(), P = geo.cols();  // K = Cout*kh*kw, P = H*W
  Tensor out = Tensor::zeros({B, Cout, Ho, Wo});
  {
    Tensor col = Tensor::empty({K, P});
    for (int64_t b = 0; b < B; ++b) {
      gemm(K, P, Cin, 1.0f, MatrixRef{wc.data(), K, true}, MatrixRef{xc.data() + b * Cin * P, P, false}, 0.0f,
           col.data(), P);
      kernels::col2im_add(col.data(), geo, out.data() + b * Cout * Ho * Wo);
    }
  }
  if (bias.defined()) {
    const Tensor bc = bias.detach().contiguous();
    float* po = out.data();
    const float* pb = bc.data();
    kernels::parallel_for(B * Cout, Ho * Wo, [&](int64_t begin, int64_t end) {
      for (int64_t r = begin; r < end; ++r) {
        float* p = po + r * Ho * Wo;
        const float bv = pb[r % Cout];
        for (int64_t i = 0; i < Ho * Wo; ++i) p[i] += bv;
      }
    });
  }
  if (needs_graph({&x, &weight, &bias})) {
    record(out, OpKind::kConvTranspose2d, {x, weight, bias}, [xc, wc, geo, B, Cin](const Tensor& g, InputGrads& grads) {
      const Tensor gc = g.contiguous();
      const int64_t K = geo.rows(), P = geo.cols();
      const int64_t out_size = geo.channels * geo.height * geo.width;
      Tensor gx = grads.needed(0) ? Tensor::empty(xc.shape()) : Tensor();
      Tensor gw = grads.needed(1) ? Tensor::zeros(wc.shape()) : Tensor();
      if (gx.defined() || gw.defined()) {
        Tensor col = Tensor::empty({K, P});
        for (int64_t b = 0; b < B; ++b) {
          kernels::im2col(gc.data() + b * out_size, geo, col.data());
          if (gx.defined())
            gemm(Cin, P, K, 1.0f, MatrixRef{wc.data(), K, false}, MatrixRef{col.data(), P, false}, 0.0f,
                 gx.data() + b * Cin * P, P);
          if (gw.defined())
            gemm(Cin, K, P, 1.0f, MatrixRef{xc.data() + b * Cin * P, P, false}, MatrixRef{col.data(), P, true}, 1.0f,
                 gw.data(), K);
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
