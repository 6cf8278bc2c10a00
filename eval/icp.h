#pragma once
// Point-to-point ICP (Besl & McKay 1992) as Open3D's registration_icp with
// TransformationEstimationPointToPoint and the default ICPConvergenceCriteria, which the public
// SHOWMe script calls on the two meshes' vertices (threshold 0.1 m, init identity):
//   correspondences: each transformed source point to its nearest target point, kept when the
//   distance is < max_correspondence_distance; update: rigid Umeyama (no scale) on them;
//   stop after max_iterations or when fitness and inlier RMSE both change by less than the
//   relative tolerances between iterations.
#include <Eigen/Core>

#include <vector>

#include "core/geometry/sim3.h"

namespace host3r::eval {

struct IcpOptions {
  double max_correspondence_distance = 0.1;  // metres
  int max_iterations = 30;
  double relative_fitness = 1e-6;
  double relative_rmse = 1e-6;
};

struct IcpResult {
  Eigen::Matrix4d target_from_source = Eigen::Matrix4d::Identity();
  double fitness = 0;      // inlier correspondences / source points
  double inlier_rmse = 0;  // metres
  int iterations = 0;
};

IcpResult icp_point_to_point(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                             const IcpOptions& options = {});

}  // namespace host3r::eval
