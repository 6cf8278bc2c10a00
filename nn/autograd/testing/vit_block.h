#pragma once
// The DUSt3R/CroCo ViT encoder block built from the autograd ops (pre-norm, fused qkv, RoPE2D
// on q and k, exact GELU MLP, LayerNorm eps 1e-6; shared/spec/pointmap-network.md):
//   x += proj(attention(rope(q), rope(k), v)) with q|k|v = qkv(norm1(x)) split head-major,
//   x += fc2(gelu(fc1(norm2(x)))).
// It is the reference workload of the PyTorch cross-check and the benchmark; the network
// module builds its own layers on the same ops.
#include <cstdint>
#include <vector>

#include "nn/autograd/ops.h"

namespace host3r::core {
class Rng;
}

namespace host3r::nn::testing {

struct VitBlock {
  int64_t dim = 0, heads = 0, hidden = 0;
  Tensor norm1_w, norm1_b, qkv_w, qkv_b, proj_w, proj_b, norm2_w, norm2_b, fc1_w, fc1_b, fc2_w, fc2_b;

  // Random weights (trunc-normal-like std 0.02, biases small, norms near identity); leaves
  // that require grad.
  static VitBlock random(int64_t dim, int64_t heads, int64_t mlp_ratio, core::Rng& rng);
  // In the order of the names below.
  std::vector<Tensor> parameters() const;
  static std::vector<const char*> parameter_names();

  // x [B, N, dim] -> [B, N, dim].
  Tensor forward(const Tensor& x, const RopePositions& positions) const;
};

}  // namespace host3r::nn::testing
