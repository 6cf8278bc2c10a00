#pragma once
// Relative pose of a pair by 3-D alignment of its two orders' pointmaps, the alternative to
// PnP (infer/pnp.h) that `host3r infer --relative-pose procrustes` uses. Order (a, b) predicts
// view b's points in camera a (pts_b_in_a); order (b, a) predicts view b's points in its own
// camera (pts_a of that order). Pixel by pixel they are the same surface points, so the
// similarity that maps the second onto the first is cam_a_from_cam_b up to the scale between
// the two orders' normalisations: weighted Umeyama with scale (core/geometry/umeyama.h) over
// view b's hand-object pixels, weight max(conf_b - 1, 0) (conf_b = order (a, b)'s confidence
// of pts_b_in_a; confidences are 1 + exp(raw) >= 1, so the least confident pixels count
// nothing). Unlike PnP it needs no focal: it uses the network's 3-D geometry of both views
// and not view b's pixel grid.
// Measured (train validation, 96 held-out pairs, shipped model, both directions averaged):
// median rotation error 33.5 deg against PnP's 40.3, better on 64 of the 96 pairs;
// estimated / true rotation angle 0.72 against 0.59.
#include "core/geometry/pointmap.h"
#include "core/geometry/rigid3.h"

#include <cstdint>
#include <span>
#include <string>

namespace host3r::infer {

struct ProcrustesOptions {
  int min_points = 12;  // pixels with positive weight; fewer -> the pair fails
};

struct ProcrustesPose {
  bool ok = false;
  std::string failure;             // why, when !ok
  core::Rigid3d cam_a_from_cam_b;  // translation in order (a, b)'s units (those of pts_b_in_a)
  double scale = 0.0;              // order (a, b)'s units per order (b, a)'s
  int num_points = 0;              // pixels with positive weight
  double rms = 0.0;                // weighted RMS residual, order (a, b)'s units
};

// own_b: view b in camera b (order (b, a)); b_in_a: view b in camera a (order (a, b));
// conf_b: H * W confidences of b_in_a; mask_b: H * W (non-zero = use) or empty (all pixels).
// Sizes must agree (caller invariant, checked). Non-finite points are skipped.
ProcrustesPose relative_pose_by_alignment(const core::Pointmap& own_b, const core::Pointmap& b_in_a,
                                          std::span<const float> conf_b, std::span<const uint8_t> mask_b,
                                          const ProcrustesOptions& options = {});

}  // namespace host3r::infer
