// 2D convolution (NCHW, square stride/padding, no dilation) by im2col + sgemm. The output of
// every image is cut into blocks of rows whose column matrix fits in the L2 cache; the
// (image, block) items are spread over the pool, each running a single-threaded sgemm on its
// own column buffer, so im2col is parallel, cache-resident and never materialised whole.
// The backward recomputes the columns instead of keeping them. Its data gradient, for stride
// 1, is the forward convolution of the output gradient with the flipped, transposed kernel
// (no col2im scatter; the GEMM's inner dimension is Cout*kh*kw instead of Cout).
#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "nn/autograd/gemm.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/ops/im2col.h"

namespace host3r::nn {
namespace {

// Column blocks of about this many floats (512 KiB, half of this CPU's L2).
constexpr int64_t kColBlockFloats = 131072;

struct BlockPlan {
  int64_t rows_per_block = 1;
  int64_t blocks_per_image = 1;
  int64_t items = 1;  // images * blocks_per_image
};

BlockPlan plan_blocks(const kernels::ConvGeometry& g, int64_t images, bool direct) {
  BlockPlan p;
  const int64_t cols_target = direct ? int64_t{1} << 14 : std::max<int64_t>(g.out_w, kColBlockFloats / g.rows());
  p.rows_per_block = std::clamp<int64_t>(cols_target / g.out_w, 1, g.out_h);
  // At least two items per thread where the image allows, so the pool stays busy.
  const int64_t want = (2 * num_threads() + images - 1) / images;
  p.rows_per_block = std::min(p.rows_per_block, std::max<int64_t>(1, g.out_h / want));
  p.blocks_per_image = (g.out_h + p.rows_per_block - 1) / p.rows_per_block;
  p.items = images * p.blocks_per_image;
  return p;
}

// Runs f(part, item_begin, item_end) over contiguous item ranges, one per pool thread; the
// ranges depend only on the item count and the thread count.
template <typename F>
void for_item_parts(int64_t items, F&& f) {
  const int parts = static_cast<int>(std::min<int64_t>(num_threads(), items));
  if (parts <= 1 || in_parallel()) {
    f(0, int64_t{0}, items);
    return;
  }
  parallel_parts(parts, [&](int t) { f(t, items * t / parts, items * (t + 1) / parts); });
}

bool is_direct(const kernels::ConvGeometry& g) { return g.kh == 1 && g.kw == 1 && g.stride == 1 && g.pad == 0; }

// out[b] (Cout x Ho*Wo) = weight (Cout x K) @ columns of image b, plus bias[c] per row when
// bias != nullptr. x holds `images` contiguous images of geometry g.
void conv_forward(const float* x, int64_t images, const kernels::ConvGeometry& g, MatrixRef weight, int64_t cout,
                  const float* bias, float* out) {
  const bool direct = is_direct(g);
  const BlockPlan plan = plan_blocks(g, images, direct);
  const int64_t K = g.rows(), P = g.cols(), img_size = g.channels * g.height * g.width;
  for_item_parts(plan.items, [&](int, int64_t begin, int64_t end) {
    Tensor col = direct ? Tensor() : Tensor::empty({K, plan.rows_per_block * g.out_w});
    for (int64_t item = begin; item < end; ++item) {
      const int64_t b = item / plan.blocks_per_image;
      const int64_t oy0 = item % plan.blocks_per_image * plan.rows_per_block;
      const int64_t oy1 = std::min(g.out_h, oy0 + plan.rows_per_block);
      const int64_t n = (oy1 - oy0) * g.out_w;
      const float* img = x + b * img_size;
      MatrixRef cols{img + oy0 * g.out_w, P, false};
      if (!direct) {
        kernels::im2col_rows(img, g, oy0, oy1, col.data());
        cols = MatrixRef{col.data(), n, false};
      }
      float* o = out + b * cout * P + oy0 * g.out_w;
      gemm(cout, n, K, 1.0f, weight, cols, 0.0f, o, P);
      if (bias != nullptr)
        for (int64_t c = 0; c < cout; ++c) {
          float* row = o + c * P;
          const float bv = bias[c];
#pragma omp simd
          for (int64_t i = 0; i < n; ++i) row[i] += bv;
        }
    }
  });
}

// gw (Cout x K) += sum over images of g[b] (Cout x P) @ columns(x[b])^T. Each part sums its
// own items; the partial sums are added in part order (deterministic for a thread count).
void conv_weight_grad(const float* x, const float* g, int64_t images, const kernels::ConvGeometry& geo, int64_t cout,
                      float* gw) {
  const bool direct = is_direct(geo);
  const BlockPlan plan = plan_blocks(geo, images, direct);
  const int64_t K = geo.rows(), P = geo.cols(), img_size = geo.channels * geo.height * geo.width;
  const int parts = static_cast<int>(std::min<int64_t>(num_threads(), plan.items));
  std::vector<Tensor> partial(std::max(parts, 1));
  for_item_parts(plan.items, [&](int part, int64_t begin, int64_t end) {
    Tensor acc = Tensor::zeros({cout, K});
    Tensor col = direct ? Tensor() : Tensor::empty({K, plan.rows_per_block * geo.out_w});
    for (int64_t item = begin; item < end; ++item) {
      const int64_t b = item / plan.blocks_per_image;
      const int64_t oy0 = item % plan.blocks_per_image * plan.rows_per_block;
      const int64_t oy1 = std::min(geo.out_h, oy0 + plan.rows_per_block);
      const int64_t n = (oy1 - oy0) * geo.out_w;
      const float* img = x + b * img_size;
      MatrixRef cols{img + oy0 * geo.out_w, P, true};
      if (!direct) {
        kernels::im2col_rows(img, geo, oy0, oy1, col.data());
        cols = MatrixRef{col.data(), n, true};
      }
      gemm(cout, K, n, 1.0f, MatrixRef{g + b * cout * P + oy0 * geo.out_w, P, false}, cols, 1.0f, acc.data(), K);
    }
    partial[part] = std::move(acc);
  });
  for (const Tensor& t : partial) {
    if (!t.defined()) continue;
    const float* pt = t.data();
    const int64_t n = cout * K;
#pragma omp simd
    for (int64_t i = 0; i < n; ++i) gw[i] += pt[i];
  }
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
  const Tensor xc = x.detach().contiguous();
  const Tensor wc = weight.detach().contiguous();
  const Tensor bc = bias.defined() ? bias.detach().contiguous() : Tensor();
  Tensor out = Tensor::empty({B, Cout, Ho, Wo});
  conv_forward(xc.data(), B, geo, MatrixRef{wc.data(), geo.rows(), false}, Cout, bc.defined() ? bc.data() : nullptr,
               out.data());
  if (needs_graph({&x, &weight, &bias})) {
    record(out, OpKind::kConv2d, {x, weight, bias}, [xc, wc, geo, B, Cout](const Tensor& g, InputGrads& grads) {
      const Tensor gc = g.contiguous();
      const int64_t K = geo.rows(), P = geo.cols();
      const int64_t img_size = geo.channels * geo.height * geo.width;
      const bool direct = is_direct(geo);
      if (grads.needed(1)) {
        Tensor gw = Tensor::zeros(wc.shape());
        conv_weight_grad(xc.data(), gc.data(), B, geo, Cout, gw.data());
        grads.set(1, std::move(gw));
      }
      if (grads.needed(0)) {
        Tensor gx = Tensor::empty(xc.shape());
        // The output gradient seen as the input of the adjoint convolution.
        const kernels::ConvGeometry adj{Cout, geo.out_h, geo.out_w, geo.kh, geo.kw, 1,
                                        geo.kh - 1 - geo.pad, geo.height, geo.width};
        if (direct) {
          conv_forward(gc.data(), B, adj, MatrixRef{wc.data(), K, true}, geo.channels, nullptr, gx.data());
        } else if (geo.stride == 1 && geo.kh == geo.kw && geo.pad <= geo.kh - 1) {
          // wt[ci][co][i][j] = w[co][ci][kh-1-i][kw-1-j].
          const int64_t Cin = geo.channels, kk = geo.kh * geo.kw;
          Tensor wt = Tensor::empty({Cin, Cout * kk});
          const float* pw = wc.data();
          float* pt = wt.data();
          for (int64_t ci = 0; ci < Cin; ++ci)
            for (int64_t co = 0; co < Cout; ++co)
              for (int64_t t = 0; t < kk; ++t) pt[(ci * Cout + co) * kk + t] = pw[(co * Cin + ci) * kk + kk - 1 - t];
          conv_forward(gc.data(), B, adj, MatrixRef{wt.data(), Cout * kk, false}, Cin, nullptr, gx.data());
        } else {
          std::memset(gx.data(), 0, sizeof(float) * gx.numel());
          Tensor col = Tensor::empty({K, P});
          for (int64_t b = 0; b < B; ++b) {
            gemm(K, P, Cout, 1.0f, MatrixRef{wc.data(), K, true}, MatrixRef{gc.data() + b * Cout * P, P, false}, 0.0f,
                 col.data(), P);
            kernels::col2im_add(col.data(), geo, gx.data() + b * img_size);
          }
        }
        grads.set(0, std::move(gx));
      }
      if (grads.needed(2)) grads.set(2, kernels::channel_sums(gc));
    });
  }
  return out;
}

}  // namespace host3r::nn
