#pragma once
// Configuration of the pairwise pointmap network (DUSt3R architecture; facts and numbers in
// shared/spec/pointmap-network.md). Loaded from configs/model/*.yaml with core::load_config.
// The official models are dust3r_vitl_512_dpt (ViT-Large encoder 1024 x 24, decoder 768 x 12,
// DPT head) and dust3r_vitl_224_linear (same trunk, linear head).
#include <array>
#include <cstdint>
#include <vector>
#include <span>
#include <string_view>
#include <utility>

#include "core/util/check.h"

namespace host3r::nn {

enum class HeadKind { kLinear, kDpt };
std::span<const std::pair<HeadKind, std::string_view>> config_enum_table(HeadKind);

// How images are brought to the network's input size (spec "Pre-processing").
enum class ResizeMode {
  kLongSide,   // 512 models: long side to `image_size`, centre crop each side to a multiple of 16
  kShortSide,  // 224 models: short side to `image_size`, centre square crop
};
std::span<const std::pair<ResizeMode, std::string_view>> config_enum_table(ResizeMode);

struct PointmapNetConfig {
  int64_t patch_size = 16;
  int64_t enc_dim = 1024;
  int64_t enc_depth = 24;
  int64_t enc_heads = 16;
  int64_t dec_dim = 768;
  int64_t dec_depth = 12;
  int64_t dec_heads = 12;
  int64_t mlp_ratio = 4;
  float rope_base = 100.0f;
  HeadKind head = HeadKind::kDpt;
  // DPT head widths (official: [96, 192, 384, 768], 256, 128).
  std::array<int64_t, 4> dpt_layer_dims = {96, 192, 384, 768};
  int64_t dpt_feature_dim = 256;
  int64_t dpt_last_dim = 128;
  // Matching head (MASt3R "catmlp+dpt", shared/spec/matching-head.md): per view an MLP on the
  // concatenated encoder and last-decoder tokens, pixel-shuffled to one L2-normalised
  // desc_dim-vector per pixel (plus a descriptor confidence exp(x) with desc_conf).
  // desc_dim 0 = no matching head (DUSt3R).
  int64_t desc_dim = 0;
  bool desc_conf = true;
  int64_t desc_mlp_ratio = 4;  // hidden width / (enc_dim + dec_dim); MASt3R: 4
  // Sub-grid of descriptors per token: the MLP gives (d + c) x s x s values per token,
  // pixel-shuffled by s, then bilinearly upsampled by patch_size / s to the image (s must
  // divide patch_size). 0 = patch_size (MASt3R: one descriptor per pixel from the MLP).
  int64_t desc_subgrid = 0;
  int64_t desc_shuffle() const { return desc_subgrid > 0 ? desc_subgrid : patch_size; }
  // Convolutional stem beside the patch projection (early convolutions, Xiao et al. 2021):
  // one 3x3 stride-2 convolution + ReLU per entry (its output channels), 2^entries =
  // patch_size, then a 1x1 convolution to enc_dim whose output is added to the patch
  // projection's tokens. The 1x1 starts at zero (init_vit, nn/model/grow.h add_conv_stem), so a
  // model with the stem starts as the same function as without. Empty = none (DUSt3R).
  std::vector<int64_t> conv_stem;
  // Input pipeline.
  ResizeMode resize = ResizeMode::kLongSide;
  int image_size = 512;

  template <typename V>
  void visit(V& v) {
    v("patch_size", patch_size, "patch embedding kernel and stride, pixels");
    v("enc_dim", enc_dim, "encoder width");
    v("enc_depth", enc_depth, "encoder blocks");
    v("enc_heads", enc_heads, "encoder attention heads");
    v("dec_dim", dec_dim, "decoder width");
    v("dec_depth", dec_depth, "decoder blocks per view");
    v("dec_heads", dec_heads, "decoder attention heads");
    v("mlp_ratio", mlp_ratio, "MLP hidden width / block width");
    v("rope_base", rope_base, "RoPE2D base frequency");
    v("head", head, "linear | dpt");
    v("dpt_layer_dims", dpt_layer_dims, "DPT reassemble widths of hooks 0..3");
    v("dpt_feature_dim", dpt_feature_dim, "DPT fusion width");
    v("dpt_last_dim", dpt_last_dim, "DPT width before the output conv");
    v("desc_dim", desc_dim, "matching-head descriptor dimension (0 = no matching head; MASt3R: 24)");
    v("desc_conf", desc_conf, "matching head also predicts a descriptor confidence");
    v("desc_mlp_ratio", desc_mlp_ratio, "matching-head MLP hidden width / (enc_dim + dec_dim)");
    v("desc_subgrid", desc_subgrid, "descriptors per token side before bilinear upsampling (0 = patch_size, MASt3R)");
    v("conv_stem", conv_stem, "3x3 stride-2 conv widths beside the patch projection (2^n = patch_size; [] = none)");
    v("resize", resize, "long_side (512 models) | short_side (224 models)");
    v("image_size", image_size, "target long side (long_side) or crop size (short_side), pixels");
  }
  void check() const;
  bool has_matching_head() const { return desc_dim > 0; }

  // Token maps the DPT head reads: [0] = encoder output, [i] = output of decoder block i
  // (DUSt3R: 0, dec_depth/2, 3*dec_depth/4, dec_depth).
  std::array<int64_t, 4> dpt_hooks() const {
    return {0, dec_depth * 2 / 4, dec_depth * 3 / 4, dec_depth};
  }
};

}  // namespace host3r::nn
