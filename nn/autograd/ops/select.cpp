// Selection for losses: where (elementwise choice by a mask), masked_select (gather of the
// masked elements into a 1-D tensor; the backward scatters back) and index_rows (gather of
// rows by index, e.g. the descriptors at sampled correspondences; the backward scatter-adds).
#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <vector>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {

Tensor where(const Tensor& cond, const Tensor& a, const Tensor& b) {
  if (!cond.defined() || !a.defined() || !b.defined())
    throw ShapeError(fmt::format("where: undefined operand (cond {}, a {}, b {})", shape_str(cond), shape_str(a),
                                 shape_str(b)));
  const Dims shape =
      kernels::broadcast_shapes("where", kernels::broadcast_shapes("where", cond.shape(), a.shape()), b.shape());
  const Tensor c = expand(cond.detach(), shape).contiguous();
  const Tensor ac = expand(a.detach(), shape).contiguous();
  const Tensor bc = expand(b.detach(), shape).contiguous();
  Tensor out = Tensor::empty(shape);
  const float* pc = c.data();
  const float* pa = ac.data();
  const float* pb = bc.data();
  float* po = out.data();
  kernels::parallel_for(out.numel(), 1, [&](int64_t begin, int64_t end) {
#pragma omp simd
    for (int64_t i = begin; i < end; ++i) po[i] = pc[i] != 0.0f ? pa[i] : pb[i];
  });
  record(out, OpKind::kWhere, {a, b}, [c, as = a.shape(), bs = b.shape()](const Tensor& g, InputGrads& grads) {
    const Tensor gc = g.contiguous();
    const float* pg = gc.data();
    const float* pc = c.data();
    for (int side = 0; side < 2; ++side) {
      if (!grads.needed(side)) continue;
      Tensor t = Tensor::empty(gc.shape());
      float* pt = t.data();
      const bool take = side == 0;
      for (int64_t i = 0; i < t.numel(); ++i) pt[i] = (pc[i] != 0.0f) == take ? pg[i] : 0.0f;
      grads.set(side, sum_to(t, side == 0 ? as : bs));
    }
  });
  return out;
}

Tensor masked_select(const Tensor& x, const Tensor& mask) {
  if (!x.defined() || !mask.defined())
    throw ShapeError(fmt::format("masked_select: x {}, mask {}", shape_str(x), shape_str(mask)));
  if (kernels::broadcast_shapes("masked_select", x.shape(), mask.shape()) != x.shape())
    throw ShapeError(fmt::format("masked_select: mask {} does not broadcast to x {}", mask.shape().str(), x.shape().str()));
  const Tensor m = expand(mask.detach(), x.shape()).contiguous();
  const Tensor xc = x.detach().contiguous();
  auto index = std::make_shared<std::vector<int64_t>>();
  const float* pm = m.data();
  for (int64_t i = 0; i < m.numel(); ++i)
    if (pm[i] != 0.0f) index->push_back(i);
  Tensor out = Tensor::empty({static_cast<int64_t>(index->size())});
  const float* px = xc.data();
  float* po = out.data();
  for (size_t i = 0; i < index->size(); ++i) po[i] = px[(*index)[i]];
  record(out, OpKind::kMaskedSelect, {x}, [index, xs = x.shape()](const Tensor& g, InputGrads& grads) {
    const Tensor gc = g.contiguous();
    Tensor gx = Tensor::zeros(xs);
    float* pgx = gx.data();
    const float* pg = gc.data();
    for (size_t i = 0; i < index->size(); ++i) pgx[(*index)[i]] = pg[i];
    grads.set(0, std::move(gx));
  });
  return out;
}

Tensor index_rows(const Tensor& x, const std::vector<int64_t>& rows) {
  if (!x.defined() || x.ndim() < 1) throw ShapeError(fmt::format("index_rows: x {} must have a first dimension", shape_str(x)));
  const int64_t n = x.size(0);
  for (const int64_t r : rows)
    if (r < 0 || r >= n) throw ShapeError(fmt::format("index_rows: row {} outside [0, {}) of x {}", r, n, shape_str(x)));
  const int64_t row = n == 0 ? 0 : x.numel() / n;
  std::vector<int64_t> out_shape = x.shape().to_vector();
  out_shape[0] = static_cast<int64_t>(rows.size());
  const Tensor xc = x.detach().contiguous();
  Tensor out = Tensor::empty(Dims(out_shape));
  const float* px = xc.data();
  float* po = out.data();
  for (size_t i = 0; i < rows.size(); ++i) std::copy(px + rows[i] * row, px + (rows[i] + 1) * row, po + int64_t(i) * row);
  auto index = std::make_shared<std::vector<int64_t>>(rows);
  record(out, OpKind::kIndexRows, {x}, [index, row, xs = x.shape()](const Tensor& g, InputGrads& grads) {
    const Tensor gc = g.contiguous();
    Tensor gx = Tensor::zeros(xs);
    float* pgx = gx.data();
    const float* pg = gc.data();
    for (size_t i = 0; i < index->size(); ++i) {
      float* dst = pgx + (*index)[i] * row;
      const float* src = pg + int64_t(i) * row;
      for (int64_t k = 0; k < row; ++k) dst[k] += src[k];
    }
    grads.set(0, std::move(gx));
  });
  return out;
}

}  // namespace host3r::nn
