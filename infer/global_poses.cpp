#include "infer/global_poses.h"

#include "core/util/check.h"
#include "core/util/log.h"

namespace host3r::infer {

GlobalPoseResult estimate_global_poses(int num_frames, const std::vector<PairEdge>& edges,
                                       const GlobalPoseOptions& options) {
  GlobalPoseResult result;
  result.cam_from_world.assign(num_frames, std::nullopt);
  result.graph = largest_connected_component(num_frames, edges);
  const ConnectedGraph& g = result.graph;
  result.failed_frames = g.isolated;
  const int n = static_cast<int>(g.frames.size());
  std::vector<RotationEdge> rot_edges;
  std::vector<TranslationEdge> trans_edges;
  rot_edges.reserve(g.edges.size());
  trans_edges.reserve(g.edges.size());
  for (const PairEdge& e : g.edges) {
    const int a = g.index_of_frame[e.i], b = g.index_of_frame[e.j];
    rot_edges.push_back({a, b, e.cam_i_from_cam_j.rotation, e.weight});
    trans_edges.push_back({a, b, e.cam_i_from_cam_j.translation, e.weight});
  }
  if (n == 1) {
    result.cam_from_world[g.frames[0]] = core::Rigid3d();
    result.ok = true;
    return result;
  }
  result.rotation = average_rotations(n, rot_edges, options.rotation);
  result.translation = average_translations(n, result.rotation.rotations, trans_edges, options.translation);
  if (!result.translation.ok && options.translation.scale == TranslationScale::kPerEdge) {
    // Direction-only constraints can be degenerate (e.g. nearly collinear directions from a
    // weak network); the measured pair translations always pin a connected graph down.
    HOST3R_LOG_WARN("translation averaging with per-edge scales failed ({}); retrying with the measured pair "
                    "translations",
                    result.translation.failure);
    TranslationAveragingOptions measured = options.translation;
    measured.scale = TranslationScale::kMeasured;
    result.translation = average_translations(n, result.rotation.rotations, trans_edges, measured);
    result.translation_fallback = true;
  }
  if (!result.translation.ok) {
    HOST3R_LOG_WARN("translation averaging failed: {}", result.translation.failure);
    result.failed_frames.clear();
    for (int f = 0; f < num_frames; ++f) result.failed_frames.push_back(f);
    return result;
  }
  for (int k = 0; k < n; ++k) {
    const core::Rigid3d world_from_cam(result.rotation.rotations[k], result.translation.centers[k]);
    result.cam_from_world[g.frames[k]] = world_from_cam.inverse();
  }
  result.ok = true;
  return result;
}

}  // namespace host3r::infer
