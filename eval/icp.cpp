#include "eval/icp.h"

#include <cmath>

#include "core/geometry/umeyama.h"
#include "core/geometry/nearest_neighbors.h"

namespace host3r::eval {

namespace {

struct Matches {
  std::vector<Eigen::Vector3d> src, dst;
  double fitness = 0, rmse = 0;
};

Matches match(const std::vector<Eigen::Vector3d>& moved, const core::PointKdTree& tree, double max_dist) {
  Matches m;
  const auto hits = tree.nearest_all(moved);
  double sum2 = 0;
  for (size_t i = 0; i < moved.size(); ++i) {
    if (hits[i].index < 0 || !(hits[i].distance < max_dist)) continue;
    m.src.push_back(moved[i]);
    m.dst.push_back(tree.points()[static_cast<size_t>(hits[i].index)]);
    sum2 += hits[i].distance * hits[i].distance;
  }
  if (!m.src.empty()) {
    m.fitness = static_cast<double>(m.src.size()) / static_cast<double>(moved.size());
    m.rmse = std::sqrt(sum2 / static_cast<double>(m.src.size()));
  }
  return m;
}

}  // namespace

IcpResult icp_point_to_point(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                             const IcpOptions& options) {
  IcpResult result;
  if (source.empty() || target.empty()) return result;
  const core::PointKdTree tree(target);
  std::vector<Eigen::Vector3d> moved = source;
  Matches m = match(moved, tree, options.max_correspondence_distance);
  result.fitness = m.fitness;
  result.inlier_rmse = m.rmse;
  for (int it = 0; it < options.max_iterations; ++it) {
    if (m.src.empty()) break;
    const auto n = static_cast<Eigen::Index>(m.src.size());
    const core::AlignmentResult fit = core::umeyama(Eigen::Map<const Eigen::Matrix3Xd>(m.src[0].data(), 3, n),
                                                    Eigen::Map<const Eigen::Matrix3Xd>(m.dst[0].data(), 3, n),
                                                    {.with_scale = false});
    if (!fit.ok()) break;  // fewer than 3 or collinear correspondences: no rigid update is determined
    const core::Sim3d& update = fit.dst_from_src;
    for (auto& p : moved) p = update * p;
    result.target_from_source = update.matrix() * result.target_from_source;
    result.iterations = it + 1;
    const Matches next = match(moved, tree, options.max_correspondence_distance);
    const bool converged = std::abs(m.fitness - next.fitness) < options.relative_fitness &&
                           std::abs(m.rmse - next.rmse) < options.relative_rmse;
    m = next;
    result.fitness = m.fitness;
    result.inlier_rmse = m.rmse;
    if (converged) break;
  }
  return result;
}

}  // namespace host3r::eval
