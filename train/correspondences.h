#pragma once
// Ground-truth pixel correspondences of a training pair, for the matching head's loss
// (shared/spec/matching-head.md "Training loss"). A view-1 pixel i with valid GT point X_i
// (view 1's frame) matches view-2 pixel j when
//   - Y = cam2_from_cam1 X_i lies in front of camera 2 and projects (camera2) to within half a
//     pixel of j on each axis (j = the nearest pixel centre, inside the image);
//   - j is valid in view 2 and its own GT depth in camera 2 agrees with Y_z to within
//     relative_depth_tolerance (the depth test: pixels occluded in view 2 fail it);
//   - and j is the best such target: when several view-1 pixels land on one view-2 pixel, the
//     one whose projection falls nearest j's centre is kept, so every match is one-to-one.
// Pixels are v * W + u.
#include <cstdint>
#include <vector>

#include "core/util/rng.h"

namespace host3r::train {

struct PairSample;

struct Correspondence {
  int32_t pixel1 = 0;
  int32_t pixel2 = 0;
  bool operator==(const Correspondence&) const = default;
};

std::vector<Correspondence> ground_truth_correspondences(const PairSample& pair,
                                                         double relative_depth_tolerance = 0.02);

// At most n of them, drawn uniformly without replacement (all when there are fewer), in
// ascending pixel1 order.
std::vector<Correspondence> sample_correspondences(std::vector<Correspondence> all, int n, core::Rng& rng);

// At most one match per patch x patch cell of each view (cells of the W-wide pixel grid), drawn
// in a uniformly random order and kept while both cells are free, then at most n of them, in
// ascending pixel1 order: the InfoNCE negatives of a match then never share its cell, so the
// loss asks for descriptors that tell cells (tokens) apart, not the pixels inside one.
std::vector<Correspondence> sample_correspondences_per_cell(std::vector<Correspondence> all, int width, int patch,
                                                            int n, core::Rng& rng);

// The same matches for the pair in the other order (PairSample::swapped()).
std::vector<Correspondence> swapped(const std::vector<Correspondence>& matches);

}  // namespace host3r::train
