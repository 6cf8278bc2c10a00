#include "nn/optim/grad_norm.h"

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "nn/autograd/threads.h"

namespace host3r::nn {
namespace {

// f(i) for every parameter index, dealt round-robin over the pool's threads.
template <typename F>
void for_each_param(size_t count, F&& f) {
  const int parts = static_cast<int>(std::min<size_t>(static_cast<size_t>(std::max(num_threads(), 1)), count));
  if (parts <= 1 || in_parallel()) {
    for (size_t i = 0; i < count; ++i) f(i);
    return;
  }
  parallel_parts(parts, [&](int part) {
    for (size_t i = static_cast<size_t>(part); i < count; i += static_cast<size_t>(parts)) f(i);
  });
}

}  // namespace

double grad_norm(const std::vector<Tensor>& params) {
  std::vector<double> sums(params.size(), 0.0);
  for_each_param(params.size(), [&](size_t i) {
    const Tensor g = params[i].grad();
    if (!g.defined()) return;
    const Tensor gc = g.is_contiguous() ? g : g.detach().contiguous();
    const float* d = gc.data();
    const int64_t n = gc.numel();
    double sq = 0.0;
#pragma omp simd reduction(+ : sq)
    for (int64_t k = 0; k < n; ++k) sq += static_cast<double>(d[k]) * static_cast<double>(d[k]);
    sums[i] = sq;
  });
  double total = 0.0;
  for (double s : sums) total += s;
  return std::sqrt(total);
}

void scale_grads(const std::vector<Tensor>& params, float factor) {
  for_each_param(params.size(), [&](size_t i) {
    const Tensor g = params[i].grad();
    if (!g.defined()) return;
    HOST3R_CHECK(g.is_contiguous());
    float* d = g.data();
    const int64_t n = g.numel();
#pragma omp simd
    for (int64_t k = 0; k < n; ++k) d[k] *= factor;
  });
}

}  // namespace host3r::nn
