#include "eval/oriented_box.h"

#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "core/util/check.h"
#include "eval/convex_hull.h"

namespace host3r::eval {

namespace {

Eigen::Vector3d to_hemisphere(Eigen::Vector3d n) {
  constexpr double kZero = 1e-12;
  auto neg = [](double c) { return c < -kZero; };
  auto zero = [](double c) { return std::abs(c) <= kZero; };
  if (neg(n.z()) || (zero(n.z()) && neg(n.y())) || (zero(n.z()) && zero(n.y()) && neg(n.x()))) n = -n;
  return n;
}

struct Rect {
  double area = std::numeric_limits<double>::infinity();
  Eigen::Vector2d axis_u = Eigen::Vector2d::UnitX();
  Eigen::Vector2d lo, hi;  // extremes along (u, u_perp)
};

Rect min_area_rectangle(const std::vector<Eigen::Vector2d>& hull) {
  Rect best;
  const size_t n = hull.size();
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector2d u = hull[(i + 1) % n] - hull[i];
    const double len = u.norm();
    if (!(len > 0)) continue;
    u /= len;
    const Eigen::Vector2d w(-u.y(), u.x());
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d hi = -lo;
    for (const auto& p : hull) {
      const Eigen::Vector2d q(p.dot(u), p.dot(w));
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const double area = (hi - lo).prod();
    if (area < best.area) best = {area, u, lo, hi};
  }
  return best;
}

}  // namespace

OrientedBox oriented_bounds(const std::vector<Eigen::Vector3d>& points, const char* what) {
  const ConvexHull3 hull = convex_hull_3d(points);
  if (hull.degenerate || hull.faces.empty()) {
    core::throw_input_error("{}: its {} vertices span less than 3 dimensions, no oriented bounding box", what,
                            points.size());
  }
  std::vector<Eigen::Vector3d> hv;
  hv.reserve(hull.vertex_indices.size());
  for (int i : hull.vertex_indices) hv.push_back(points[static_cast<size_t>(i)]);

  std::set<std::pair<long long, long long>> seen;
  std::vector<Eigen::Vector3d> candidates;
  for (const auto& normal : hull.normals) {
    if (normal.squaredNorm() == 0) continue;
    const Eigen::Vector3d n = to_hemisphere(normal);
    const double theta = std::atan2(n.y(), n.x());
    const double phi = std::acos(std::clamp(n.z(), -1.0, 1.0));
    if (seen.emplace(std::llround(theta * 10.0), std::llround(phi * 10.0)).second) candidates.push_back(n);
  }
  std::vector<OrientedBox> boxes(candidates.size());
  const int64_t nc = static_cast<int64_t>(candidates.size());
#pragma omp parallel for schedule(dynamic)
  for (int64_t c = 0; c < nc; ++c) {
    const Eigen::Vector3d& n = candidates[static_cast<size_t>(c)];
    // Any orthonormal (a, b) spanning the plane: the rectangle search is rotation invariant.
    const Eigen::Vector3d a = (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(n).normalized();
    const Eigen::Vector3d b = n.cross(a);
    std::vector<Eigen::Vector2d> flat;
    flat.reserve(hv.size());
    double hmin = std::numeric_limits<double>::infinity(), hmax = -hmin;
    for (const auto& p : hv) {
      flat.emplace_back(p.dot(a), p.dot(b));
      hmin = std::min(hmin, p.dot(n));
      hmax = std::max(hmax, p.dot(n));
    }
    const Rect r = min_area_rectangle(convex_hull_2d(std::move(flat)));
    OrientedBox& box = boxes[static_cast<size_t>(c)];
    const Eigen::Vector3d u3 = r.axis_u.x() * a + r.axis_u.y() * b;
    box.axes.col(0) = u3;
    box.axes.col(1) = n.cross(u3);
    box.axes.col(2) = n;
    box.extents = Eigen::Vector3d(r.hi.x() - r.lo.x(), r.hi.y() - r.lo.y(), hmax - hmin);
    box.center = box.axes * Eigen::Vector3d(0.5 * (r.lo.x() + r.hi.x()), 0.5 * (r.lo.y() + r.hi.y()), 0.5 * (hmin + hmax));
  }
  // First candidate (hull face order) of minimum volume, as the sequential search would pick.
  OrientedBox best;
  double best_volume = std::numeric_limits<double>::infinity();
  for (const auto& box : boxes) {
    if (box.volume() < best_volume) best_volume = box.volume(), best = box;
  }
  HOST3R_CHECK(std::isfinite(best_volume));
  return best;
}

}  // namespace host3r::eval
