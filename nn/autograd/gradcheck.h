#pragma once
// Gradient check by central differences (ggml test-backend-ops style), for tests.
// For y = f(inputs), the scalar L = sum(y * R) with a fixed random R is differentiated two
// ways: by the autograd backward pass and by (L(x + eps) - L(x - eps)) / (2 eps) per input
// element, with L accumulated in double. An element passes when
// |analytic - numeric| <= tol * (1 + |numeric|).
#include <functional>
#include <string>
#include <vector>

#include "nn/autograd/tensor.h"

namespace host3r::nn {

struct GradcheckResult {
  bool ok = true;
  double max_error = 0.0;  // max of |a - n| / (1 + |n|)
  std::string message;     // first failures, "input 1 [3]: analytic 0.5 numeric 0.7"
};

using TensorFn = std::function<Tensor(const std::vector<Tensor>&)>;

// Inputs are copied; `wrt` lists which inputs to check (all when empty).
GradcheckResult gradcheck(const TensorFn& f, const std::vector<Tensor>& inputs, float eps, float tol,
                          const std::vector<int>& wrt = {});

}  // namespace host3r::nn
