#pragma once
// Gradient-norm clipping helpers: the global L2 norm of a parameter set's gradients and the
// in-place scaling that clips it. Parallel over parameters (each parameter whole on one pool
// thread, its sum of squares in double in a fixed order, the sums added in parameter order), so
// the norm is bit-identical for any thread count.
#include <vector>

#include "nn/autograd/tensor.h"

namespace host3r::nn {

// sqrt(sum over parameters with a gradient of sum_i g_i^2); 0 when none has one.
double grad_norm(const std::vector<Tensor>& params);

// g *= factor for every parameter's gradient (gradients must be contiguous; none: skipped).
void scale_grads(const std::vector<Tensor>& params, float factor);

}  // namespace host3r::nn
