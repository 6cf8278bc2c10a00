// Unary elementwise ops. Each op is one functor holding its forward value and its derivative
// (in terms of the input x and/or the output y), plus flags saying which of the two its
// backward keeps alive.
#include <cmath>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

using kernels::fast_erf;
using kernels::fast_exp;

template <typename Op>
Tensor unary(const Tensor& x, OpKind kind, Op op) {
  const Tensor src = x.is_contiguous() ? x : x.detach().contiguous();
  Tensor y = Tensor::empty(x.shape());
  const float* px = src.data();
  float* py = y.data();
  kernels::parallel_for(x.numel(), 4, [&](int64_t begin, int64_t end) {
#pragma omp simd
    for (int64_t i = begin; i < end; ++i) py[i] = op.forward(px[i]);
  });
  if (needs_graph({&x})) {
    const Tensor saved_x = Op::kSavesInput ? src.detach() : Tensor();
    const Tensor saved_y = Op::kSavesOutput ? y.detach() : Tensor();
    record(y, kind, {x}, [op, saved_x, saved_y](const Tensor& g, InputGrads& grads) {
      const Tensor gc = g.is_contiguous() ? g : g.contiguous();
      Tensor gx = Tensor::empty(gc.shape());
      const float* pg = gc.data();
      const float* sx = saved_x.defined() ? saved_x.data() : nullptr;
      const float* sy = saved_y.defined() ? saved_y.data() : nullptr;
      float* pgx = gx.data();
      kernels::parallel_for(gc.numel(), 4, [&](int64_t begin, int64_t end) {
#pragma omp simd
        for (int64_t i = begin; i < end; ++i)
          pgx[i] = pg[i] * op.derivative(sx ? sx[i] : 0.0f, sy ? sy[i] : 0.0f);
      });
      grads.set(0, std::move(gx));
    });
  }
  return y;
}

struct NegOp {
  static constexpr bool kSavesInput = false, kSavesOutput = false;
  float forward(float x) const { return -x; }
  float derivative(float, float) const { return -1.0f; }
};
struct ExpOp {
  static constexpr bool kSavesInput = false, kSavesOutput = true;
  float forward(float x) const { return fast_exp(x); }
  float derivative(float, float y) const { return y; }
};
struct LogOp {
  static constexpr bool kSavesInput = true, kSavesOutput = false;
  float forward(float x) const { return std::log(x); }
  float derivative(float x, float) const { return 1.0f / x; }
};
struct Expm1Op {
  static constexpr bool kSavesInput = false, kSavesOutput = true;
  float forward(float x) const { return std::expm1(x); }
  float derivative(float, float y) const { return y + 1.0f; }
};
struct SqrtOp {
  static constexpr bool kSavesInput = false, kSavesOutput = true;
  float forward(float x) const { return std::sqrt(x); }
  float derivative(float, float y) const { return 0.5f / y; }
};
struct PowOp {
  static constexpr bool kSavesInput = true, kSavesOutput = false;
  float p;
  float forward(float x) const { return p == 2.0f ? x * x : std::pow(x, p); }
  float derivative(float x, float) const { return p == 2.0f ? 2.0f * x : p * std::pow(x, p - 1.0f); }
};
struct AbsOp {
  static constexpr bool kSavesInput = true, kSavesOutput = false;
  float forward(float x) const { return std::fabs(x); }
  float derivative(float x, float) const { return x > 0.0f ? 1.0f : (x < 0.0f ? -1.0f : 0.0f); }
};
struct ReluOp {
  static constexpr bool kSavesInput = false, kSavesOutput = true;
  float forward(float x) const { return x > 0.0f ? x : 0.0f; }
  float derivative(float, float y) const { return y > 0.0f ? 1.0f : 0.0f; }
};
struct GeluOp {
  static constexpr bool kSavesInput = true, kSavesOutput = false;
  float forward(float x) const { return 0.5f * x * (1.0f + fast_erf(x * 0.70710678118654752f)); }
  // Phi(x) + x phi(x)
  float derivative(float x, float) const {
    return 0.5f * (1.0f + fast_erf(x * 0.70710678118654752f)) +
           x * 0.39894228040143268f * fast_exp(-0.5f * x * x);
  }
};
struct SigmoidOp {
  static constexpr bool kSavesInput = false, kSavesOutput = true;
  float forward(float x) const { return kernels::fast_sigmoid(x); }
  float derivative(float, float y) const { return y * (1.0f - y); }
};
struct TanhOp {
  static constexpr bool kSavesInput = false, kSavesOutput = true;
  float forward(float x) const { return kernels::fast_tanh(x); }
  float derivative(float, float y) const { return 1.0f - y * y; }
};
struct ClampMinOp {
  static constexpr bool kSavesInput = true, kSavesOutput = false;
  float lo;
  float forward(float x) const { return x > lo ? x : lo; }
  float derivative(float x, float) const { return x > lo ? 1.0f : 0.0f; }
};

}  // namespace

Tensor neg(const Tensor& x) { return unary(x, OpKind::kNeg, NegOp{}); }
Tensor exp(const Tensor& x) { return unary(x, OpKind::kExp, ExpOp{}); }
Tensor log(const Tensor& x) { return unary(x, OpKind::kLog, LogOp{}); }
Tensor expm1(const Tensor& x) { return unary(x, OpKind::kExpm1, Expm1Op{}); }
Tensor sqrt(const Tensor& x) { return unary(x, OpKind::kSqrt, SqrtOp{}); }
Tensor pow(const Tensor& x, float exponent) { return unary(x, OpKind::kPow, PowOp{exponent}); }
Tensor abs(const Tensor& x) { return unary(x, OpKind::kAbs, AbsOp{}); }
Tensor relu(const Tensor& x) { return unary(x, OpKind::kRelu, ReluOp{}); }
Tensor gelu(const Tensor& x) { return unary(x, OpKind::kGelu, GeluOp{}); }
Tensor sigmoid(const Tensor& x) { return unary(x, OpKind::kSigmoid, SigmoidOp{}); }
Tensor tanh(const Tensor& x) { return unary(x, OpKind::kTanh, TanhOp{}); }
Tensor clamp_min(const Tensor& x, float lo) { return unary(x, OpKind::kClampMin, ClampMinOp{lo}); }

}  // namespace host3r::nn
