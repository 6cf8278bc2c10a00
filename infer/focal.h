#pragma once
// Focal length of a view from its own pointmap (the DUSt3R/HOSt3R recipe,
// shared/spec/pointmap-network.md "Focal length and relative pose from a pair"):
//   principal point pp at the image centre (W/2, H/2) -- the reference's convention, half a
//   pixel off the pixel-centre convention of core::PinholeCamera, kept so results match;
//   r = (x/z, y/z) per pixel (non-finite -> 0), pix = (u, v) - pp;
//   f0 = mean(r . pix) / mean(|r|^2);
//   10 Weiszfeld iterations: w = 1 / max(|pix - f r|, 1e-8), f = mean(w r . pix) / mean(w |r|^2).
// This is the robust (L1) fit of pix ~= f r, i.e. one focal for both axes (square pixels).
#include "core/geometry/pointmap.h"

#include <Eigen/Core>

#include <cstdint>
#include <span>

namespace host3r::infer {

struct FocalOptions {
  int iterations = 10;  // Weiszfeld iterations after the least-squares start
};

struct FocalEstimate {
  double focal = 0.0;       // pixels
  double initial = 0.0;     // the least-squares f0
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();
  int pixels_used = 0;
  bool ok() const { return focal > 0.0 && pixels_used > 0; }
};

// pointmap: a view's points in its own camera frame. mask: empty (every pixel, as the
// reference) or H*W entries, non-zero = use the pixel (e.g. confident hand-object pixels).
FocalEstimate estimate_focal_weiszfeld(const core::Pointmap& pointmap,
                                       std::span<const uint8_t> mask = {},
                                       const FocalOptions& options = {});

// The same with an explicit principal point (pixels).
FocalEstimate estimate_focal_weiszfeld(const core::Pointmap& pointmap,
                                       const Eigen::Vector2d& principal_point,
                                       std::span<const uint8_t> mask = {},
                                       const FocalOptions& options = {});

}  // namespace host3r::infer
