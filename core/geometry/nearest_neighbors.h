#pragma once
// Exact nearest-neighbour queries on a 3D point set: a KD-tree (nanoflann, leaf size 10)
// over a copy of the points. Plays the role of scipy's cKDTree in the public scripts.
#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <vector>

namespace host3r::core {

class PointKdTree {
 public:
  explicit PointKdTree(std::vector<Eigen::Vector3d> points);
  ~PointKdTree();
  PointKdTree(const PointKdTree&) = delete;
  PointKdTree& operator=(const PointKdTree&) = delete;

  size_t size() const;
  const std::vector<Eigen::Vector3d>& points() const;

  struct Hit {
    int64_t index = -1;    // -1 when the tree is empty
    double distance = 0;   // Euclidean, same units as the points
  };
  Hit nearest(const Eigen::Vector3d& query) const;
  // Nearest neighbour of every query (parallel over queries with OpenMP).
  std::vector<Hit> nearest_all(const std::vector<Eigen::Vector3d>& queries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace host3r::core
