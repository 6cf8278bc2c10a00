// Shape ops: reshape, permute/transpose, slice, expand, (un)squeeze, contiguous.
// All but contiguous (and reshape of non-contiguous data) are views sharing the buffer.
#include <fmt/format.h>

#include <numeric>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

Dims resolve_shape(const Tensor& x, const Dims& shape) {
  Dims out = shape;
  int infer = -1;
  int64_t known = 1;
  for (int i = 0; i < shape.size(); ++i) {
    if (shape[i] == -1) {
      if (infer >= 0) throw ShapeError(fmt::format("reshape: two -1 extents in {}", shape.str()));
      infer = i;
    } else if (shape[i] < 0) {
      throw ShapeError(fmt::format("reshape: negative extent in {}", shape.str()));
    } else {
      known *= shape[i];
    }
  }
  if (infer >= 0) {
    if (known == 0 || x.numel() % known != 0)
      throw ShapeError(fmt::format("reshape: cannot reshape {} to {}", x.shape().str(), shape.str()));
    out[infer] = x.numel() / known;
  }
  if (out.numel() != x.numel())
    throw ShapeError(fmt::format("reshape: cannot reshape {} ({} elements) to {}", x.shape().str(),
                                 x.numel(), shape.str()));
  return out;
}

}  // namespace

Tensor contiguous(const Tensor& x) {
  if (x.is_contiguous()) return x;
  Tensor out = Tensor::empty(x.shape());
  kernels::copy_to_contiguous(x, out.data());
  record(out, OpKind::kContiguous, {x}, [](const Tensor& g, InputGrads& grads) { grads.set(0, g); });
  return out;
}

Tensor reshape(const Tensor& x, const Dims& shape) {
  const Dims target = resolve_shape(x, shape);
  if (target == x.shape()) return x;
  const Tensor src = contiguous(x);
  Tensor out = make_view(src.storage(), target, contiguous_strides(target), src.offset());
  record(out, OpKind::kReshape, {src}, [xs = x.shape()](const Tensor& g, InputGrads& grads) {
    grads.set(0, reshape(g, xs));
  });
  return out;
}

Tensor permute(const Tensor& x, const Dims& order) {
  if (order.size() != x.ndim())
    throw ShapeError(fmt::format("permute: order {} for shape {}", order.str(), x.shape().str()));
  Dims shape, strides, inverse = Dims::filled(x.ndim(), -1);
  for (int i = 0; i < order.size(); ++i) {
    const int d = kernels::wrap_axis("permute", static_cast<int>(order[i]), x.ndim());
    if (inverse[d] != -1)
      throw ShapeError(fmt::format("permute: order {} repeats an axis (shape {})", order.str(), x.shape().str()));
    inverse[d] = i;
    shape.push_back(x.size(d));
    strides.push_back(x.stride(d));
  }
  Tensor out = make_view(x.storage(), shape, strides, x.offset());
  record(out, OpKind::kPermute, {x}, [inverse](const Tensor& g, InputGrads& grads) {
    grads.set(0, permute(g, inverse));
  });
  return out;
}

Tensor transpose(const Tensor& x, int d0, int d1) {
  const int a = kernels::wrap_axis("transpose", d0, x.ndim());
  const int b = kernels::wrap_axis("transpose", d1, x.ndim());
  Dims order;
  for (int i = 0; i < x.ndim(); ++i) order.push_back(i);
  order[a] = b;
  order[b] = a;
  return permute(x, order);
}

Tensor slice(const Tensor& x, int dim, int64_t start, int64_t end) {
  const int d = kernels::wrap_axis("slice", dim, x.ndim());
  const int64_t n = x.size(d);
  const int64_t s = start < 0 ? start + n : start;
  const int64_t e = end < 0 ? end + n : std::min(end, n);
  if (s < 0 || s > e || e > n)
    throw ShapeError(fmt::format("slice: [{}, {}) out of range for dim {} of {}", start, end, dim, x.shape().str()));
  Dims shape = x.shape();
  shape[d] = e - s;
  Tensor out = make_view(x.storage(), shape, x.strides(), x.offset() + s * x.stride(d));
  record(out, OpKind::kSlice, {x}, [d, s](const Tensor& g, InputGrads& grads) { grads.set_region(0, g, d, s); });
  return out;
}

Tensor expand(const Tensor& x, const Dims& shape) {
  if (shape.size() < x.ndim())
    throw ShapeError(fmt::format("expand: cannot expand {} to {}", x.shape().str(), shape.str()));
  const int lead = shape.size() - x.ndim();
  Dims strides = Dims::filled(shape.size(), 0);
  for (int i = 0; i < x.ndim(); ++i) {
    if (x.size(i) == shape[lead + i]) {
      strides[lead + i] = x.stride(i);
    } else if (x.size(i) != 1) {
      throw ShapeError(fmt::format("expand: cannot expand {} to {}", x.shape().str(), shape.str()));
    }
  }
  if (shape == x.shape()) return x;
  Tensor out = make_view(x.storage(), shape, strides, x.offset());
  record(out, OpKind::kExpand, {x}, [xs = x.shape()](const Tensor& g, InputGrads& grads) {
    grads.set(0, sum_to(g, xs));
  });
  return out;
}

// A view with new geometry over x's buffer whose gradient is reshaped back.
static Tensor restride(const Tensor& x, const Dims& shape, const Dims& strides) {
  Tensor out = make_view(x.storage(), shape, strides, x.offset());
  record(out, OpKind::kReshape, {x}, [xs = x.shape()](const Tensor& g, InputGrads& grads) {
    grads.set(0, reshape(g, xs));
  });
  return out;
}

Tensor unsqueeze(const Tensor& x, int dim) {
  const int d = kernels::wrap_axis("unsqueeze", dim, x.ndim() + 1);
  Dims shape = x.shape(), strides = x.strides();
  shape.insert(d, 1);
  strides.insert(d, d < x.ndim() ? x.stride(d) * x.size(d) : 1);
  return restride(x, shape, strides);
}

Tensor squeeze(const Tensor& x, int dim) {
  const int d = kernels::wrap_axis("squeeze", dim, x.ndim());
  if (x.size(d) != 1)
    throw ShapeError(fmt::format("squeeze: dim {} of {} is not 1", dim, x.shape().str()));
  Dims shape = x.shape(), strides = x.strides();
  shape.erase(d);
  strides.erase(d);
  return restride(x, shape, strides);
}

Tensor select(const Tensor& x, int dim, int64_t index) {
  const int d = kernels::wrap_axis("select", dim, x.ndim());
  const int64_t i = index < 0 ? index + x.size(d) : index;
  if (i < 0 || i >= x.size(d))
    throw ShapeError(fmt::format("select: index {} out of range for dim {} of {}", index, dim, x.shape().str()));
  return squeeze(slice(x, d, i, i + 1), d);
}

}  // namespace host3r::nn
