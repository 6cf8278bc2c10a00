#include "nn/model/pointmap_config.h"

namespace host3r::nn {

std::span<const std::pair<HeadKind, std::string_view>> config_enum_table(HeadKind) {
  static constexpr std::pair<HeadKind, std::string_view> kTable[] = {{HeadKind::kLinear, "linear"},
                                                                      {HeadKind::kDpt, "dpt"}};
  return kTable;
}

std::span<const std::pair<ResizeMode, std::string_view>> config_enum_table(ResizeMode) {
  static constexpr std::pair<ResizeMode, std::string_view> kTable[] = {{ResizeMode::kLongSide, "long_side"},
                                                                        {ResizeMode::kShortSide, "short_side"}};
  return kTable;
}

void PointmapNetConfig::check() const {
  auto positive = [](const char* key, int64_t v) {
    if (v <= 0) core::throw_input_error("{} must be positive, got {}", key, v);
  };
  positive("patch_size", patch_size);
  positive("enc_dim", enc_dim);
  positive("enc_depth", enc_depth);
  positive("enc_heads", enc_heads);
  positive("dec_dim", dec_dim);
  positive("dec_depth", dec_depth);
  positive("dec_heads", dec_heads);
  positive("mlp_ratio", mlp_ratio);
  positive("dpt_feature_dim", dpt_feature_dim);
  positive("dpt_last_dim", dpt_last_dim);
  for (int64_t d : dpt_layer_dims) positive("dpt_layer_dims[i]", d);
  if (enc_dim % enc_heads != 0 || (enc_dim / enc_heads) % 4 != 0) {
    core::throw_input_error("enc_dim / enc_heads must be an integer divisible by 4 (RoPE2D), got {} / {}", enc_dim,
                            enc_heads);
  }
  if (dec_dim % dec_heads != 0 || (dec_dim / dec_heads) % 4 != 0) {
    core::throw_input_error("dec_dim / dec_heads must be an integer divisible by 4 (RoPE2D), got {} / {}", dec_dim,
                            dec_heads);
  }
  if (desc_dim < 0) core::throw_input_error("desc_dim must be 0 (no matching head) or positive, got {}", desc_dim);
  if (desc_dim > 0) positive("desc_mlp_ratio", desc_mlp_ratio);
  if (desc_subgrid < 0 || (desc_subgrid > 0 && patch_size % desc_subgrid != 0))
    core::throw_input_error("desc_subgrid must be 0 or divide patch_size {}, got {}", patch_size, desc_subgrid);
  if (!conv_stem.empty()) {
    for (int64_t w : conv_stem) positive("conv_stem[i]", w);
    if (conv_stem.size() >= 63 || (int64_t{1} << conv_stem.size()) != patch_size)
      core::throw_input_error("conv_stem: 2^(number of entries) must equal patch_size {}, got {} entries",
                              patch_size, conv_stem.size());
  }
  if (!(rope_base > 0)) core::throw_input_error("rope_base must be positive, got {}", rope_base);
  if (image_size <= 0 || image_size % patch_size != 0) {
    core::throw_input_error("image_size must be a positive multiple of patch_size {}, got {}", patch_size, image_size);
  }
}

}  // namespace host3r::nn
