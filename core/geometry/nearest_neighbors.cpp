#include "core/geometry/nearest_neighbors.h"

#include <nanoflann.hpp>

#include <cmath>

namespace host3r::core {

namespace {

struct Adaptor {
  const std::vector<Eigen::Vector3d>* pts;
  size_t kdtree_get_point_count() const { return pts->size(); }
  double kdtree_get_pt(size_t idx, size_t dim) const { return (*pts)[idx][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>, Adaptor, 3, uint32_t>;

}  // namespace

struct PointKdTree::Impl {
  std::vector<Eigen::Vector3d> points;
  Adaptor adaptor;
  std::unique_ptr<Tree> tree;
};

PointKdTree::PointKdTree(std::vector<Eigen::Vector3d> points) : impl_(std::make_unique<Impl>()) {
  impl_->points = std::move(points);
  impl_->adaptor.pts = &impl_->points;
  if (!impl_->points.empty()) {
    impl_->tree = std::make_unique<Tree>(3, impl_->adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
}

PointKdTree::~PointKdTree() = default;

size_t PointKdTree::size() const { return impl_->points.size(); }
const std::vector<Eigen::Vector3d>& PointKdTree::points() const { return impl_->points; }

PointKdTree::Hit PointKdTree::nearest(const Eigen::Vector3d& query) const {
  Hit hit;
  if (!impl_->tree) return hit;
  uint32_t index = 0;
  double dist2 = 0;
  nanoflann::KNNResultSet<double, uint32_t> result(1);
  result.init(&index, &dist2);
  impl_->tree->findNeighbors(result, query.data(), nanoflann::SearchParams());
  hit.index = index;
  hit.distance = std::sqrt(dist2);
  return hit;
}

std::vector<PointKdTree::Hit> PointKdTree::nearest_all(const std::vector<Eigen::Vector3d>& queries) const {
  std::vector<Hit> hits(queries.size());
  const int64_t n = static_cast<int64_t>(queries.size());
#pragma omp parallel for schedule(static)
  for (int64_t i = 0; i < n; ++i) hits[static_cast<size_t>(i)] = nearest(queries[static_cast<size_t>(i)]);
  return hits;
}

}  // namespace host3r::core
