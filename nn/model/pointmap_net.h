#pragma once
// The pairwise pointmap network (DUSt3R: CroCo ViT encoder with RoPE2D, two cross-attending
// decoder stacks, one linear or DPT head per view). Architecture, parameter names and shapes
// follow shared/spec/pointmap-network.md exactly, so the official checkpoints load as is
// (weight_io.h) and outputs match the reference implementation.
//
// Parameters live in a name -> Tensor table declared by weight_table(config) in the official
// state-dict order. forward() is autograd-aware (training); infer() runs the same computation
// in no-grad mode, so every activation is freed as soon as the next layer consumed it (the
// decoder keeps only the token maps the head reads).
//
// Images are [B, 3, H, W] float tensors in [-1, 1] (preprocess.h), H and W multiples of the
// patch size (odd token grids such as 512x336 included). Both views of a pair must have the
// same batch size; they may differ in size.
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "nn/autograd/ops.h"
#include "nn/model/pointmap_config.h"

namespace host3r::core {
class Rng;
}

namespace host3r::nn {

struct WeightSpec {
  std::string name;  // official DUSt3R state-dict name, e.g. "enc_blocks.0.attn.qkv.weight"
  Dims shape;
};
// Every tensor of the model in state-dict order (mask_token, unused by the forward pass, is
// included because the checkpoints carry it).
std::vector<WeightSpec> weight_table(const PointmapNetConfig& config);

struct ViewOutput {
  Tensor pts3d;  // [B, H, W, 3]; view 1: its own camera frame; view 2: view 1's frame
  Tensor conf;   // [B, H, W], 1 + exp(raw) >= 1
  // Matching head only (config desc_dim > 0), else undefined:
  Tensor desc;       // [B, H, W, desc_dim], unit length per pixel
  Tensor desc_conf;  // [B, H, W], exp(raw) > 0 (desc_conf only)
};
struct PairOutput {
  ViewOutput view1;
  ViewOutput view2;
};
// Intermediate tensors for verification: token maps [B, N, C] and raw head outputs
// [B, 4, H, W] (channels x, y, z, confidence before post-processing).
struct PairTrace {
  Tensor enc1, enc2;                // enc_norm outputs
  std::vector<Tensor> dec1, dec2;   // outputs of decoder blocks 1..dec_depth (last with dec_norm)
  Tensor head1, head2;
  Tensor local1, local2;  // raw matching-head outputs [B, desc_dim (+1), H, W] (matching head only)
};

class PointmapNet {
 public:
  // Allocates every declared tensor (zero-filled); call init_vit() or load weights.
  explicit PointmapNet(PointmapNetConfig config);

  const PointmapNetConfig& config() const { return config_; }
  const std::vector<WeightSpec>& table() const { return table_; }
  bool has(const std::string& name) const { return params_.count(name) != 0; }
  // Throws std::out_of_range naming the tensor when it is not declared.
  const Tensor& param(const std::string& name) const;
  // The parameters in table order.
  std::vector<Tensor> parameters() const;
  int64_t num_parameters() const;
  void set_requires_grad(bool value);

  // Initialisation for training from scratch as CroCo/DUSt3R do: Linear weights (and the
  // patch embedding viewed as [out, in*k*k]) xavier-uniform, Linear biases 0, LayerNorm 1/0,
  // mask_token normal(0, 0.02); DPT convolutions PyTorch's default uniform(+-1/sqrt(fan_in)).
  void init_vit(core::Rng& rng);

  // Activation recomputation per transformer block (off by default): when on, a recorded
  // forward keeps only each encoder/decoder block's inputs and recomputes the block's
  // activations during backward (graph.h checkpoint()), which lets ViT-Large configurations
  // train in far less memory for about one extra forward pass of the blocks. Results and
  // gradients are the same. The network must outlive the backward pass of a forward it ran.
  void set_recompute(bool on) { recompute_ = on; }
  bool recompute() const { return recompute_; }

  // Full forward pass, recorded for backward when parameters require grad.
  PairOutput forward(const Tensor& img1, const Tensor& img2, PairTrace* trace = nullptr) const;
  // The same in two parts, so that a view's encoder output can serve every pair it is in (a
  // video's frames are encoded once, not once per pair): encode_views() is the encoder
  // (enc_norm output [B, N, E] and its token grid), decode() the decoders and heads of a pair of
  // encoded batches (same B). forward(img1, img2) == decode(encode_views(img1), encode_views(img2))
  // bit for bit.
  struct Encoded {
    Tensor tokens;  // [B, N, E]
    int64_t grid_h = 0, grid_w = 0;
  };
  Encoded encode_views(const Tensor& img) const;
  PairOutput decode(const Encoded& view1, const Encoded& view2, PairTrace* trace = nullptr) const;
  // No-grad forward pass for inference.
  PairOutput infer(const Tensor& img1, const Tensor& img2) const;

  // Pieces (exposed for tests and tools). Tokens are [B, N, C], N = h * w row-major.
  Tensor encode(const Tensor& img, int64_t& grid_h, int64_t& grid_w) const;
  Tensor head(int view, const std::vector<Tensor>& token_maps, int64_t grid_h, int64_t grid_w) const;
  static ViewOutput postprocess(const Tensor& raw);
  // Matching head of a view: encoder tokens [B, N, E] and last decoder tokens [B, N, D] ->
  // raw [B, desc_dim (+1), H, W]; describe() turns it into desc / desc_conf of `out`.
  Tensor local_features(int view, const Tensor& enc_tokens, const Tensor& dec_tokens, int64_t grid_h,
                        int64_t grid_w) const;
  void describe(const Tensor& raw, ViewOutput& out) const;

 private:
  const Tensor& p(const std::string& name) const { return param(name); }
  Tensor self_attention(const std::string& prefix, const Tensor& x, int64_t heads,
                        const RopePositions& pos) const;
  Tensor cross_attention(const std::string& prefix, const Tensor& x, const Tensor& y, int64_t heads,
                         const RopePositions& xpos, const RopePositions& ypos) const;
  Tensor mlp(const std::string& prefix, const Tensor& x) const;
  Tensor encoder_block(int64_t i, const Tensor& x, const RopePositions& pos) const;
  Tensor decoder_block(const std::string& prefix, const Tensor& x, const Tensor& y, const RopePositions& xpos,
                       const RopePositions& ypos) const;
  // The parameters whose names start with prefix + "." (one block's).
  std::vector<Tensor> block_params(const std::string& prefix) const;
  Tensor dpt_head(const std::string& prefix, const std::vector<Tensor>& token_maps, int64_t grid_h,
                  int64_t grid_w) const;

  PointmapNetConfig config_;
  std::vector<WeightSpec> table_;
  std::unordered_map<std::string, Tensor> params_;
  bool recompute_ = false;
};

}  // namespace host3r::nn
