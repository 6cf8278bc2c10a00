#pragma once
// The prediction for one directed pair (a, b): view a's points in camera a and view b's points
// in camera a, each with a per-pixel confidence (>= 1, the network's 1 + exp(raw)); with a
// matching head also both views' descriptors of that forward pass.
#include "core/geometry/pointmap.h"
#include "infer/matching.h"

#include <vector>

namespace host3r::infer {

struct PairPointmaps {
  core::Pointmap pts_a;        // view a in camera a
  std::vector<float> conf_a;   // H * W
  core::Pointmap pts_b_in_a;   // view b in camera a
  std::vector<float> conf_b;   // H * W
  DescriptorMap desc_a, desc_b;  // matching head only (dim 0 otherwise)
  bool has_descriptors() const { return desc_a.dim > 0 && desc_b.dim > 0; }
};

}  // namespace host3r::infer
