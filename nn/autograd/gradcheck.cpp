#include "nn/autograd/gradcheck.h"

#include <fmt/format.h>

#include <cmath>

#include "core/util/rng.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

double weighted_sum(const Tensor& y, const std::vector<float>& r) {
  const std::vector<float> v = y.to_vector();
  double s = 0.0;
  for (size_t i = 0; i < v.size(); ++i) s += static_cast<double>(v[i]) * r[i];
  return s;
}

}  // namespace

GradcheckResult gradcheck(const TensorFn& f, const std::vector<Tensor>& inputs, float eps, float tol,
                          const std::vector<int>& wrt) {
  std::vector<Tensor> xs;
  for (const Tensor& t : inputs) {
    Tensor c = Tensor::empty(t.shape());
    c.copy_from_(t);
    xs.push_back(c);
  }
  std::vector<int> which = wrt;
  if (which.empty())
    for (size_t i = 0; i < xs.size(); ++i) which.push_back(static_cast<int>(i));
  for (int i : which) xs[i].set_requires_grad(true);
  Tensor y = f(xs);
  core::Rng rng(1234);
  std::vector<float> r(y.numel());
  for (float& v : r) v = static_cast<float>(rng.uniform(-1.0, 1.0));
  mul(y, Tensor::from_vector(y.shape(), r)).backward(Tensor::ones(y.shape()));
  GradcheckResult res;
  int reported = 0;
  NoGradGuard no_grad;
  for (int i : which) {
    const Tensor g = xs[i].grad();
    const std::vector<float> ga = g.defined() ? g.to_vector() : std::vector<float>(xs[i].numel(), 0.0f);
    float* p = xs[i].data();
    for (int64_t k = 0; k < xs[i].numel(); ++k) {
      const float saved = p[k];
      p[k] = saved + eps;
      const double lp = weighted_sum(f(xs), r);
      p[k] = saved - eps;
      const double lm = weighted_sum(f(xs), r);
      p[k] = saved;
      const double num = (lp - lm) / (2.0 * eps);
      const double err = std::fabs(ga[k] - num) / (1.0 + std::fabs(num));
      res.max_error = std::max(res.max_error, err);
      if (!(err <= tol)) {
        res.ok = false;
        if (reported++ < 5)
          res.message += fmt::format("input {} [{}]: analytic {} numeric {}\n", i, k, ga[k], num);
      }
    }
  }
  return res;
}

}  // namespace host3r::nn
