// Broadcasting binary elementwise ops: add, sub, mul, div (tensor-tensor and tensor-scalar).
// Each op's forward functor and backward closure sit together below.
#include <fmt/format.h>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

template <typename F>
Tensor binary_forward(const char* name, const Tensor& a, const Tensor& b, F f) {
  if (!a.defined() || !b.defined())
    throw ShapeError(fmt::format("{}: undefined operand ({} and {})", name, shape_str(a), shape_str(b)));
  const Dims shape = kernels::broadcast_shapes(name, a.shape(), b.shape());
  Tensor out = Tensor::empty(shape);
  const Dims so = out.strides();
  const Dims sa = kernels::broadcast_strides(a, shape);
  const Dims sb = kernels::broadcast_strides(b, shape);
  const Dims* strides[3] = {&so, &sa, &sb};
  const kernels::StridedLoop loop = kernels::make_loop(shape, strides, 3);
  float* po = out.data();
  const float* pa = a.data();
  const float* pb = b.data();
  if (loop.ndim == 0) {
    if (out.numel() == 1) po[0] = f(pa[0], pb[0]);
    return out;
  }
  kernels::for_each_row(loop, [&](int64_t oo, int64_t oa, int64_t ob, int64_t n, int64_t s0, int64_t s1,
                                  int64_t s2) {
    float* o = po + oo;
    const float* x = pa + oa;
    const float* y = pb + ob;
    if (s0 == 1 && s1 == 1 && s2 == 1) {
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) o[i] = f(x[i], y[i]);
    } else if (s0 == 1 && s1 == 1 && s2 == 0) {
      const float yv = y[0];
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) o[i] = f(x[i], yv);
    } else if (s0 == 1 && s1 == 0 && s2 == 1) {
      const float xv = x[0];
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) o[i] = f(xv, y[i]);
    } else {
      for (int64_t i = 0; i < n; ++i) o[i * s0] = f(x[i * s1], y[i * s2]);
    }
  });
  return out;
}

template <typename F>
Tensor scalar_forward(const Tensor& a, F f) {
  const Tensor src = a.is_contiguous() ? a : a.detach().contiguous();
  Tensor out = Tensor::empty(a.shape());
  const float* x = src.data();
  float* o = out.data();
  kernels::parallel_for(a.numel(), 1, [&](int64_t begin, int64_t end) {
#pragma omp simd
    for (int64_t i = begin; i < end; ++i) o[i] = f(x[i]);
  });
  return out;
}

}  // namespace

Tensor add(const Tensor& a, const Tensor& b) {
  Tensor out = binary_forward("add", a, b, [](float x, float y) { return x + y; });
  record(out, OpKind::kAdd, {a, b}, [sa = a.shape(), sb = b.shape()](const Tensor& g, InputGrads& grads) {
    if (grads.needed(0)) grads.set(0, sum_to(g, sa));
    if (grads.needed(1)) grads.set(1, sum_to(g, sb));
  });
  return out;
}

Tensor sub(const Tensor& a, const Tensor& b) {
  Tensor out = binary_forward("sub", a, b, [](float x, float y) { return x - y; });
  record(out, OpKind::kSub, {a, b}, [sa = a.shape(), sb = b.shape()](const Tensor& g, InputGrads& grads) {
    if (grads.needed(0)) grads.set(0, sum_to(g, sa));
    if (grads.needed(1)) grads.set(1, sum_to(neg(g), sb));
  });
  return out;
}

Tensor mul(const Tensor& a, const Tensor& b) {
  Tensor out = binary_forward("mul", a, b, [](float x, float y) { return x * y; });
  if (needs_graph({&a, &b})) {
    // Each input's gradient needs only the other input.
    Tensor saved_a = b.requires_grad() ? a.detach() : Tensor();
    Tensor saved_b = a.requires_grad() ? b.detach() : Tensor();
    record(out, OpKind::kMul, {a, b},
           [saved_a, saved_b, sa = a.shape(), sb = b.shape()](const Tensor& g, InputGrads& grads) {
             if (grads.needed(0)) grads.set(0, sum_to(mul(g, saved_b), sa));
             if (grads.needed(1)) grads.set(1, sum_to(mul(g, saved_a), sb));
           });
  }
  return out;
}

Tensor div(const Tensor& a, const Tensor& b) {
  Tensor out = binary_forward("div", a, b, [](float x, float y) { return x / y; });
  if (needs_graph({&a, &b})) {
    Tensor saved_b = b.detach();
    Tensor saved_out = b.requires_grad() ? out.detach() : Tensor();
    record(out, OpKind::kDiv, {a, b},
           [saved_b, saved_out, sa = a.shape(), sb = b.shape()](const Tensor& g, InputGrads& grads) {
             const Tensor ga = div(g, saved_b);
             if (grads.needed(0)) grads.set(0, sum_to(ga, sa));
             // d(a/b)/db = -(a/b)/b
             if (grads.needed(1)) grads.set(1, sum_to(neg(mul(ga, saved_out)), sb));
           });
  }
  return out;
}

Tensor add(const Tensor& a, float s) {
  Tensor out = scalar_forward(a, [s](float x) { return x + s; });
  record(out, OpKind::kAdd, {a}, [](const Tensor& g, InputGrads& grads) { grads.set(0, g); });
  return out;
}

Tensor mul(const Tensor& a, float s) {
  Tensor out = scalar_forward(a, [s](float x) { return x * s; });
  record(out, OpKind::kMul, {a}, [s](const Tensor& g, InputGrads& grads) { grads.set(0, mul(g, s)); });
  return out;
}

Tensor rsub(float s, const Tensor& a) {
  Tensor out = scalar_forward(a, [s](float x) { return s - x; });
  record(out, OpKind::kSub, {a}, [](const Tensor& g, InputGrads& grads) { grads.set(0, neg(g)); });
  return out;
}

}  // namespace host3r::nn
