#pragma once
// Synthetic hand-object-like scenes for the test ladders and benchmarks of infer/ (no network):
// cameras orbiting an object at the origin, exact or corrupted relative poses, and exact
// pointmaps of a sphere "object" as the network would output them.
#include "core/geometry/camera.h"
#include "core/geometry/pointmap.h"
#include "core/geometry/rigid3.h"
#include "core/util/rng.h"
#include "infer/pair_graph.h"

#include <optional>
#include <vector>

namespace host3r::infer {

struct OrbitSceneOptions {
  int num_frames = 20;
  double distance = 0.6;          // camera centre to the origin, metres
  double distance_jitter = 0.1;   // relative
  double look_jitter = 0.02;      // metres: look-at point jitter around the origin
};

// cam_from_world of cameras on a sphere around the origin looking at it (z towards the object),
// random roll. Deterministic in rng.
std::vector<core::Rigid3d> make_orbit_cameras(const OrbitSceneOptions& options, core::Rng& rng);

struct EdgeCorruption {
  double rotation_sigma_deg = 0.0;     // isotropic tangent noise per axis
  double translation_sigma = 0.0;      // relative to |t_ij|, per axis
  double outlier_fraction = 0.0;       // edges replaced by a random rotation and translation
};

// One PairEdge per pair with cam_i_from_cam_j from the ground truth, corrupted as asked;
// weight 1, statistics filled as for a perfect PnP. `is_outlier` (optional) flags replaced edges.
std::vector<PairEdge> make_relative_edges(const std::vector<core::Rigid3d>& cam_from_world,
                                          const std::vector<std::pair<int, int>>& pairs,
                                          const EdgeCorruption& corruption, core::Rng& rng,
                                          std::vector<char>* is_outlier = nullptr);

// Pointmap (camera frame) of a sphere of `radius` centred at `center_world`, seen by camera
// with cam_from_world; pixels that miss the sphere are invalid (0, 0, 0).
core::Pointmap sphere_pointmap(const core::PinholeCamera& camera, const core::Rigid3d& cam_from_world,
                               const Eigen::Vector3d& center_world, double radius);

// Per-frame errors of estimated poses after the similarity that best maps their camera centres
// onto the ground-truth centres (Umeyama), as the SHOWMe protocol aligns: rotation error (deg)
// and centre distance (ground-truth units). Every estimate must be present; aligned = false
// when the centres are degenerate (then the errors are of the unaligned poses).
struct AlignedPoseErrors {
  std::vector<double> rotation_deg;
  std::vector<double> position;
  bool aligned = false;
};
AlignedPoseErrors aligned_pose_errors(const std::vector<std::optional<core::Rigid3d>>& est,
                                      const std::vector<core::Rigid3d>& gt);

}  // namespace host3r::infer
