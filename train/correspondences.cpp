#include "train/correspondences.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geometry/rigid3.h"
#include "core/util/check.h"
#include "train/pair_data.h"

namespace host3r::train {

namespace {
// The order every function here returns (pixel1 is unique within a match set).
void sort_by_pixel1(std::vector<Correspondence>& m) {
  std::sort(m.begin(), m.end(), [](const Correspondence& a, const Correspondence& b) { return a.pixel1 < b.pixel1; });
}
}  // namespace

std::vector<Correspondence> ground_truth_correspondences(const PairSample& p, double relative_depth_tolerance) {
  const int w = p.width, h = p.height, n = w * h;
  HOST3R_CHECK(p.pts1.size() == size_t(3 * n) && p.pts2.size() == size_t(3 * n));
  HOST3R_CHECK(p.valid1.size() == size_t(n) && p.valid2.size() == size_t(n));
  const core::Rigid3d cam2_from_cam1 = core::Rigid3d::from_matrix(p.cam1_from_cam2).inverse();
  const Eigen::Matrix3d r = cam2_from_cam1.rotation;
  const Eigen::Vector3d t = cam2_from_cam1.translation;
  auto in_cam2 = [&](const std::vector<float>& pts, int i) {
    return Eigen::Vector3d(r * Eigen::Vector3d(pts[size_t(3 * i)], pts[size_t(3 * i + 1)], pts[size_t(3 * i + 2)]) + t);
  };
  const core::PinholeCamera& k = p.camera2;
  // Best view-1 pixel per view-2 pixel: squared distance of its projection to the centre.
  std::vector<int32_t> best(size_t(n), -1);
  std::vector<double> best_d2(size_t(n), std::numeric_limits<double>::infinity());
  for (int i = 0; i < n; ++i) {
    if (!p.valid1[size_t(i)]) continue;
    const Eigen::Vector3d y = in_cam2(p.pts1, i);
    if (!(y.z() > 0) || !y.allFinite()) continue;
    const double u = k.fx * y.x() / y.z() + k.cx, v = k.fy * y.y() / y.z() + k.cy;
    const double uj = std::round(u), vj = std::round(v);
    if (!(uj >= 0 && uj < w && vj >= 0 && vj < h)) continue;
    const int j = int(vj) * w + int(uj);
    if (!p.valid2[size_t(j)]) continue;
    const double zj = in_cam2(p.pts2, j).z();
    if (!(std::abs(zj - y.z()) <= relative_depth_tolerance * y.z())) continue;
    const double d2 = (u - uj) * (u - uj) + (v - vj) * (v - vj);
    if (d2 < best_d2[size_t(j)]) {
      best_d2[size_t(j)] = d2;
      best[size_t(j)] = i;
    }
  }
  std::vector<Correspondence> out;
  for (int j = 0; j < n; ++j)
    if (best[size_t(j)] >= 0) out.push_back({best[size_t(j)], int32_t(j)});
  sort_by_pixel1(out);
  return out;
}

std::vector<Correspondence> sample_correspondences(std::vector<Correspondence> all, int n, core::Rng& rng) {
  HOST3R_CHECK(n >= 0);
  if (int64_t(all.size()) > n) {
    // Partial Fisher-Yates: the first n entries become a uniform sample without replacement.
    for (int64_t i = 0; i < n; ++i) {
      const int64_t j = rng.uniform_int(i, int64_t(all.size()) - 1);
      std::swap(all[size_t(i)], all[size_t(j)]);
    }
    all.resize(size_t(n));
  }
  sort_by_pixel1(all);
  return all;
}

std::vector<Correspondence> sample_correspondences_per_cell(std::vector<Correspondence> all, int width, int patch,
                                                            int n, core::Rng& rng) {
  HOST3R_CHECK(width > 0 && patch > 0 && n >= 0);
  for (int64_t i = int64_t(all.size()) - 1; i > 0; --i) std::swap(all[size_t(i)], all[size_t(rng.uniform_int(0, i))]);
  const int cells_x = (width + patch - 1) / patch;
  auto cell = [&](int32_t pixel) { return (pixel / width) / patch * cells_x + (pixel % width) / patch; };
  std::vector<int> used1, used2;
  std::vector<Correspondence> out;
  for (const Correspondence& c : all) {
    if (int(out.size()) >= n) break;
    const int a = cell(c.pixel1), b = cell(c.pixel2);
    if (std::find(used1.begin(), used1.end(), a) != used1.end() || std::find(used2.begin(), used2.end(), b) != used2.end())
      continue;
    used1.push_back(a);
    used2.push_back(b);
    out.push_back(c);
  }
  sort_by_pixel1(out);
  return out;
}

std::vector<Correspondence> swapped(const std::vector<Correspondence>& matches) {
  std::vector<Correspondence> out;
  out.reserve(matches.size());
  for (const Correspondence& c : matches) out.push_back({c.pixel2, c.pixel1});
  sort_by_pixel1(out);
  return out;
}

}  // namespace host3r::train
