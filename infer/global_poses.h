#pragma once
// Global poses from pairwise relative poses: largest connected component -> rotation
// averaging -> translation averaging (shared/spec/pose-averaging.md). The world frame is the
// camera frame of the component's first frame (its pose is the identity); frames outside the
// component are reported as failed.
#include "core/geometry/rigid3.h"
#include "infer/pair_graph.h"
#include "infer/rotation_averaging.h"
#include "infer/translation_averaging.h"

#include <optional>
#include <vector>

namespace host3r::infer {

struct GlobalPoseOptions {
  RotationAveragingOptions rotation;
  TranslationAveragingOptions translation;
};

struct GlobalPoseResult {
  std::vector<std::optional<core::Rigid3d>> cam_from_world;  // per frame; nullopt = failed
  std::vector<int> failed_frames;
  ConnectedGraph graph;                   // component used (edges with frame ids)
  RotationAveragingResult rotation;       // indexed by position in graph.frames / graph.edges
  TranslationAveragingResult translation;
  bool ok = false;                        // translation averaging succeeded
  // Per-edge-scale translation averaging was degenerate (e.g. collinear directions) and the
  // measured pair translations were used instead.
  bool translation_fallback = false;
};

GlobalPoseResult estimate_global_poses(int num_frames, const std::vector<PairEdge>& edges,
                                       const GlobalPoseOptions& options = {});

}  // namespace host3r::infer
