#pragma once
// A deeper decoder for a trained model, computing the same function (function-preserving growth,
// as Net2Net's deeper networks, Chen et al. ICLR 2016): decoder blocks are inserted into both
// decoder stacks as copies of the block before them with their residual outputs zeroed
// (attn.proj, cross_attn.proj, mlp.fc2: weights and biases), so each new block is the identity
// at the start and training grows it from there. The DPT head reads decoder levels
// (PointmapNetConfig::dpt_hooks: 0, D/2, 3D/4, D); the original blocks keep their order and the new
// ones go at the end of each stretch between two hooks, so every hooked level of the grown
// model equals the original's. Every other tensor is copied.
#include <cstdint>

#include "nn/model/pointmap_net.h"

namespace host3r::nn {

// For each decoder block of a model with `dec_depth` blocks (0-based), the original block it
// starts as (0-based) and whether it starts as the identity. Throws core::InputError when some
// stretch between two hooks would hold fewer blocks than the original's (e.g. a smaller depth).
struct GrownBlock {
  int64_t source = 0;
  bool identity = false;
};
std::vector<GrownBlock> grown_decoder_layout(const PointmapNetConfig& from, int64_t dec_depth);

// The grown model (its config is net's with dec_depth replaced).
PointmapNet grow_decoder(const PointmapNet& net, int64_t dec_depth);

// The model with a convolutional stem of these widths (PointmapNetConfig::conv_stem) beside its
// patch projection, computing the same function: every tensor of net copied, the stem's 3x3
// convolutions initialised as init_vit does (seeded), its 1x1 output convolution zero. Throws
// core::InputError when net already has a stem or the widths do not fit its patch size.
PointmapNet add_conv_stem(const PointmapNet& net, const std::vector<int64_t>& widths, uint64_t seed);

}  // namespace host3r::nn
