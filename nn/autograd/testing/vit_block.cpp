#include "nn/autograd/testing/vit_block.h"

#include "core/util/rng.h"

namespace host3r::nn::testing {
namespace {

Tensor param(const Dims& shape, core::Rng& rng, float stddev, float mean = 0.0f) {
  Tensor t = Tensor::randn(shape, rng, stddev);
  if (mean != 0.0f) {
    float* p = t.data();
    for (int64_t i = 0; i < t.numel(); ++i) p[i] += mean;
  }
  t.set_requires_grad();
  return t;
}

}  // namespace

VitBlock VitBlock::random(int64_t dim, int64_t heads, int64_t mlp_ratio, core::Rng& rng) {
  VitBlock b;
  b.dim = dim;
  b.heads = heads;
  b.hidden = dim * mlp_ratio;
  b.norm1_w = param({dim}, rng, 0.1f, 1.0f);
  b.norm1_b = param({dim}, rng, 0.1f);
  b.qkv_w = param({3 * dim, dim}, rng, 0.02f);
  b.qkv_b = param({3 * dim}, rng, 0.02f);
  b.proj_w = param({dim, dim}, rng, 0.02f);
  b.proj_b = param({dim}, rng, 0.02f);
  b.norm2_w = param({dim}, rng, 0.1f, 1.0f);
  b.norm2_b = param({dim}, rng, 0.1f);
  b.fc1_w = param({b.hidden, dim}, rng, 0.02f);
  b.fc1_b = param({b.hidden}, rng, 0.02f);
  b.fc2_w = param({dim, b.hidden}, rng, 0.02f);
  b.fc2_b = param({dim}, rng, 0.02f);
  return b;
}

std::vector<Tensor> VitBlock::parameters() const {
  return {norm1_w, norm1_b, qkv_w, qkv_b, proj_w, proj_b, norm2_w, norm2_b, fc1_w, fc1_b, fc2_w, fc2_b};
}

std::vector<const char*> VitBlock::parameter_names() {
  return {"norm1.weight", "norm1.bias", "attn.qkv.weight", "attn.qkv.bias", "attn.proj.weight", "attn.proj.bias",
          "norm2.weight", "norm2.bias", "mlp.fc1.weight",  "mlp.fc1.bias",  "mlp.fc2.weight",   "mlp.fc2.bias"};
}

Tensor VitBlock::forward(const Tensor& x, const RopePositions& positions) const {
  const int64_t B = x.size(0), N = x.size(1), D = dim / heads;
  const Tensor h = layer_norm(x, norm1_w, norm1_b, 1e-6f);
  // [B, N, 3, H, D] -> [3, B, H, N, D]: q, k, v are strided views of the qkv output.
  const Tensor qkv = permute(reshape(linear(h, qkv_w, qkv_b), {B, N, 3, heads, D}), {2, 0, 3, 1, 4});
  const Tensor q = rope2d(select(qkv, 0, 0), positions);
  const Tensor k = rope2d(select(qkv, 0, 1), positions);
  const Tensor o = attention(q, k, select(qkv, 0, 2));
  const Tensor x1 = add(x, linear(reshape(transpose(o, 1, 2), {B, N, dim}), proj_w, proj_b));
  const Tensor m = linear(gelu(linear(layer_norm(x1, norm2_w, norm2_b, 1e-6f), fc1_w, fc1_b)), fc2_w, fc2_b);
  return add(x1, m);
}

}  // namespace host3r::nn::testing
