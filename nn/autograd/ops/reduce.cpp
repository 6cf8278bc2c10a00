// Reductions over axes: sum, mean, max, norm (and sum_to for broadcast gradients).
// All four share one kernel that views the input as [kept, reduced] (or [reduced, kept])
// without copying when the layout allows; each op's backward is next to its forward.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

enum class Reduce { kSum, kMax, kSumSquares };

struct ReducePlan {
  std::vector<bool> reduced;
  Dims keep_shape;  // keepdim output shape
  Dims out_shape;   // requested output shape
  int64_t count = 1;
};

ReducePlan plan(const char* name, const Tensor& x, const std::vector<int>& axes, bool keepdim) {
  ReducePlan p;
  p.reduced.assign(x.ndim(), axes.empty());
  for (int a : axes) {
    const int w = kernels::wrap_axis(name, a, x.ndim());
    if (p.reduced[w] && !axes.empty())
      throw ShapeError(fmt::format("{}: axis {} repeated for shape {}", name, a, x.shape().str()));
    p.reduced[w] = true;
  }
  for (int d = 0; d < x.ndim(); ++d) {
    p.keep_shape.push_back(p.reduced[d] ? 1 : x.size(d));
    if (p.reduced[d]) p.count *= x.size(d);
    if (!p.reduced[d] || keepdim) p.out_shape.push_back(p.reduced[d] ? 1 : x.size(d));
  }
  return p;
}

float identity(Reduce r) { return r == Reduce::kMax ? -std::numeric_limits<float>::infinity() : 0.0f; }

// Reduces x to the keepdim shape.
Tensor reduce_kernel(const Tensor& x, const ReducePlan& p, Reduce r) {
  Tensor out = Tensor::empty(p.keep_shape);
  float* po = out.data();
  const int64_t kept = out.numel();
  const int64_t red = p.count;
  if (red == 0) {
    out.fill_(identity(r));
    return out;
  }
  // Layout 1: kept dims then reduced dims, row-major.
  Dims order_kr, order_rk;
  for (int d = 0; d < x.ndim(); ++d)
    if (!p.reduced[d]) order_kr.push_back(d);
  for (int d = 0; d < x.ndim(); ++d)
    if (p.reduced[d]) { order_kr.push_back(d); order_rk.push_back(d); }
  for (int d = 0; d < x.ndim(); ++d)
    if (!p.reduced[d]) order_rk.push_back(d);
  const Tensor kr = x.detach().permute(order_kr);
  const Tensor rk = x.detach().permute(order_rk);
  const auto row_reduce = [&](const float* src) {
    kernels::parallel_for(kept, red, [&](int64_t begin, int64_t end) {
      for (int64_t k = begin; k < end; ++k) {
        const float* row = src + k * red;
        float acc = identity(r);
        if (r == Reduce::kSum) {
#pragma omp simd reduction(+ : acc)
          for (int64_t i = 0; i < red; ++i) acc += row[i];
        } else if (r == Reduce::kSumSquares) {
#pragma omp simd reduction(+ : acc)
          for (int64_t i = 0; i < red; ++i) acc += row[i] * row[i];
        } else {
          for (int64_t i = 0; i < red; ++i) acc = std::max(acc, row[i]);
        }
        po[k] = acc;
      }
    });
  };
  if (kr.is_contiguous()) {
    row_reduce(kr.data());
  } else if (rk.is_contiguous()) {
    const float* src = rk.data();
    kernels::parallel_for(kept, red, [&](int64_t begin, int64_t end) {
      for (int64_t k = begin; k < end; ++k) po[k] = identity(r);
      for (int64_t i = 0; i < red; ++i) {
        const float* row = src + i * kept;
        if (r == Reduce::kSum) {
#pragma omp simd
          for (int64_t k = begin; k < end; ++k) po[k] += row[k];
        } else if (r == Reduce::kSumSquares) {
#pragma omp simd
          for (int64_t k = begin; k < end; ++k) po[k] += row[k] * row[k];
        } else {
          for (int64_t k = begin; k < end; ++k) po[k] = std::max(po[k], row[k]);
        }
      }
    });
  } else {
    const Tensor tmp = kr.contiguous();
    row_reduce(tmp.data());
  }
  return out;
}

}  // namespace

Tensor sum(const Tensor& x, const std::vector<int>& axes, bool keepdim) {
  const ReducePlan p = plan("sum", x, axes, keepdim);
  Tensor out = reduce_kernel(x, p, Reduce::kSum).reshape(p.out_shape);
  out = out.detach();
  record(out, OpKind::kSum, {x}, [keep = p.keep_shape, xs = x.shape()](const Tensor& g, InputGrads& grads) {
    grads.set(0, expand(reshape(g, keep), xs));
  });
  return out;
}

Tensor mean(const Tensor& x, const std::vector<int>& axes, bool keepdim) {
  const ReducePlan p = plan("mean", x, axes, keepdim);
  Tensor out = reduce_kernel(x, p, Reduce::kSum).detach();
  const float inv = p.count ? 1.0f / static_cast<float>(p.count) : std::numeric_limits<float>::quiet_NaN();
  float* po = out.data();
  for (int64_t i = 0; i < out.numel(); ++i) po[i] *= inv;
  out = out.reshape(p.out_shape).detach();
  record(out, OpKind::kMean, {x}, [keep = p.keep_shape, xs = x.shape(), inv](const Tensor& g, InputGrads& grads) {
    grads.set(0, expand(reshape(mul(g, inv), keep), xs));
  });
  return out;
}

Tensor max(const Tensor& x, const std::vector<int>& axes, bool keepdim) {
  const ReducePlan p = plan("max", x, axes, keepdim);
  if (p.count == 0) throw ShapeError(fmt::format("max: empty reduction of shape {}", x.shape().str()));
  const Tensor keep = reduce_kernel(x, p, Reduce::kMax);
  Tensor out = keep.reshape(p.out_shape).detach();
  if (needs_graph({&x})) {
    record(out, OpKind::kMax, {x}, [xd = x.detach(), keep, p](const Tensor& g, InputGrads& grads) {
      // Gradient split evenly between tied maxima.
      const Tensor mask = Tensor::empty(xd.shape());
      {
        const Tensor eq = sub(xd, keep);  // 0 where x equals its maximum
        float* m = mask.data();
        const float* e = eq.data();
        for (int64_t i = 0; i < mask.numel(); ++i) m[i] = e[i] == 0.0f ? 1.0f : 0.0f;
      }
      const Tensor counts = reduce_kernel(mask, p, Reduce::kSum);
      grads.set(0, mul(mask, div(reshape(g, p.keep_shape), counts)));
    });
  }
  return out;
}

Tensor norm(const Tensor& x, const std::vector<int>& axes, bool keepdim) {
  const ReducePlan p = plan("norm", x, axes, keepdim);
  Tensor keep = reduce_kernel(x, p, Reduce::kSumSquares);
  float* pk = keep.data();
  for (int64_t i = 0; i < keep.numel(); ++i) pk[i] = std::sqrt(pk[i]);
  Tensor out = keep.reshape(p.out_shape).detach();
  if (needs_graph({&x})) {
    record(out, OpKind::kNorm, {x}, [xd = x.detach(), keep, p](const Tensor& g, InputGrads& grads) {
      Tensor scale = div(reshape(g, p.keep_shape), keep);
      float* s = scale.data();
      const float* n = keep.data();
      for (int64_t i = 0; i < scale.numel(); ++i)
        if (n[i] == 0.0f) s[i] = 0.0f;
      grads.set(0, mul(xd, scale));
    });
  }
  return out;
}

Tensor sum_to(const Tensor& x, const Dims& shape) {
  if (x.shape() == shape) return x;
  const int lead = x.ndim() - shape.size();
  if (lead < 0) throw ShapeError(fmt::format("sum_to: cannot reduce {} to {}", x.shape().str(), shape.str()));
  std::vector<int> axes;
  for (int d = 0; d < x.ndim(); ++d) {
    if (d < lead) {
      axes.push_back(d);
    } else if (shape[d - lead] == 1 && x.size(d) != 1) {
      axes.push_back(d);
    } else if (shape[d - lead] != x.size(d)) {
      throw ShapeError(fmt::format("sum_to: cannot reduce {} to {}", x.shape().str(), shape.str()));
    }
  }
  if (axes.empty()) return reshape(x, shape);
  return reshape(sum(x, axes, true), shape);
}

}  // namespace host3r::nn
