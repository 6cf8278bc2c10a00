// Fully connected layer y = x W^T + b on one sgemm (bias preloaded into the output, beta = 1).
#include <fmt/format.h>

#include <cstring>

#include "nn/autograd/gemm.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

// Column sums of a row-major [rows, cols] matrix into out[cols], deterministic per thread count.
void column_sums(const float* g, int64_t rows, int64_t cols, float* out) {
  kernels::parallel_for(cols, rows, [&](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) out[c] = 0.0f;
    for (int64_t r = 0; r < rows; ++r) {
      const float* row = g + r * cols;
#pragma omp simd
      for (int64_t c = begin; c < end; ++c) out[c] += row[c];
    }
  });
}

}  // namespace

Tensor linear(const Tensor& x, const Tensor& weight, const Tensor& bias) {
  if (!x.defined() || !weight.defined() || weight.ndim() != 2 || x.ndim() < 1 || x.size(-1) != weight.size(1))
    throw ShapeError(fmt::format("linear: input {} does not match weight {} (expected [..., in] and [out, in])",
                                 shape_str(x), shape_str(weight)));
  const int64_t in = weight.size(1), out_f = weight.size(0);
  if (bias.defined() && (bias.ndim() != 1 || bias.size(0) != out_f))
    throw ShapeError(fmt::format("linear: bias {} for weight {}", bias.shape().str(), weight.shape().str()));
  const Tensor x2 = reshape(x.detach(), {-1, in});
  const Tensor w = weight.is_contiguous() ? weight.detach() : weight.detach().contiguous();
  const int64_t rows = x2.size(0);
  Dims shape = x.shape();
  shape[shape.size() - 1] = out_f;
  Tensor out = Tensor::empty(shape);
  float* po = out.data();
  if (bias.defined()) {
    const Tensor bc = bias.detach().contiguous();
    const float* pb = bc.data();
    kernels::parallel_for(rows, out_f, [&](int64_t begin, int64_t end) {
      for (int64_t r = begin; r < end; ++r) std::memcpy(po + r * out_f, pb, sizeof(float) * out_f);
    });
  }
  gemm(rows, out_f, in, 1.0f, MatrixRef{x2.data(), in, false}, MatrixRef{w.data(), in, true},
       bias.defined() ? 1.0f : 0.0f, po, out_f);
  if (needs_graph({&x, &weight, &bias})) {
    const Tensor saved_x = weight.requires_grad() ? x2 : Tensor();
    const Tensor saved_w = x.requires_grad() ? w : Tensor();
    record(out, OpKind::kLinear, {x, weight, bias},
           [saved_x, saved_w, xs = x.shape(), in, out_f](const Tensor& g, InputGrads& grads) {
             const Tensor g2 = reshape(g.contiguous(), {-1, out_f});
             const int64_t rows = g2.size(0);
             if (grads.needed(0)) {
               Tensor gx = Tensor::empty(xs);
               gemm(rows, in, out_f, 1.0f, MatrixRef{g2.data(), out_f, false},
                    MatrixRef{saved_w.data(), in, false}, 0.0f, gx.data(), in);
               grads.set(0, std::move(gx));
             }
             if (grads.needed(1)) {
               Tensor gw = Tensor::empty({out_f, in});
               gemm(out_f, in, rows, 1.0f, MatrixRef{g2.data(), out_f, true},
                    MatrixRef{saved_x.data(), in, false}, 0.0f, gw.data(), in);
               grads.set(1, std::move(gw));
             }
             if (grads.needed(2)) {
               Tensor gb = Tensor::empty({out_f});
               column_sums(g2.data(), rows, out_f, gb.data());
               grads.set(2, std::move(gb));
             }
           });
  }
  return out;
}

}  // namespace host3r::nn
