// Concatenation along one dim; the backward hands each input its slice of the gradient.
#include <fmt/format.h>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {

Tensor concat(const std::vector<Tensor>& xs, int dim) {
  if (xs.empty()) throw ShapeError("concat: no inputs");
  const int d = kernels::wrap_axis("concat", dim, xs[0].ndim());
  Dims shape = xs[0].shape();
  int64_t total = 0;
  for (const Tensor& x : xs) {
    bool ok = x.defined() && x.ndim() == shape.size();
    for (int i = 0; ok && i < shape.size(); ++i) ok = i == d || x.size(i) == shape[i];
    if (!ok) {
      std::string all;
      for (const Tensor& t : xs) all += (all.empty() ? "" : ", ") + shape_str(t);
      throw ShapeError(fmt::format("concat: shapes differ outside dim {}: {}", dim, all));
    }
    total += x.size(d);
  }
  shape[d] = total;
  Tensor out = Tensor::empty(shape);
  std::vector<int64_t> starts;
  int64_t at = 0;
  for (const Tensor& x : xs) {
    starts.push_back(at);
    Dims part = shape;
    part[d] = x.size(d);
    make_view(out.storage(), part, out.strides(), at * out.stride(d)).copy_from_(x.detach());
    at += x.size(d);
  }
  record(out, OpKind::kConcat, xs, [starts, d, xs_shapes = [&] {
    std::vector<int64_t> n; for (const Tensor& x : xs) n.push_back(x.size(d)); return n; }()](const Tensor& g, InputGrads& grads) {
    for (size_t i = 0; i < starts.size(); ++i)
      if (grads.needed(i)) grads.set(i, slice(g, d, starts[i], starts[i] + xs_shapes[i]));
  });
  return out;
}

}  // namespace host3r::nn
