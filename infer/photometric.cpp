#include "infer/photometric.h"

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/stats.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace host3r::infer {

void PhotometricOptions::check() const {
  if (levels < 1 || levels > 8) core::throw_input_error("photometric: levels must be 1..8, got {}", levels);
  if (iterations < 1) core::throw_input_error("photometric: iterations must be >= 1, got {}", iterations);
  if (stride < 1 || stride > 64) core::throw_input_error("photometric: stride must be 1..64, got {}", stride);
  if (min_pixels < 6) core::throw_input_error("photometric: min_pixels must be >= 6, got {}", min_pixels);
  if (!(max_change_deg > 0.0 && max_change_deg <= 180.0))
    core::throw_input_error("photometric: max_change_deg must be in (0, 180], got {}", max_change_deg);
  if (!(huber_k > 0.0 && std::isfinite(huber_k)))
    core::throw_input_error("photometric: huber_k must be > 0, got {}", huber_k);
}

namespace {

using Level = GreyPyramid::Level;

void gradients(Level& l) {
  const int w = l.width, h = l.height;
  l.gx.assign(size_t(w) * h, 0.0f);
  l.gy.assign(size_t(w) * h, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      const int x0 = std::max(x - 1, 0), x1 = std::min(x + 1, w - 1);
      const int y0 = std::max(y - 1, 0), y1 = std::min(y + 1, h - 1);
      if (x1 > x0) l.gx[i] = (l.grey[size_t(y) * w + x1] - l.grey[size_t(y) * w + x0]) / float(x1 - x0);
      if (y1 > y0) l.gy[i] = (l.grey[size_t(y1) * w + x] - l.grey[size_t(y0) * w + x]) / float(y1 - y0);
    }
}

Level half(const Level& l) {
  Level o;
  o.width = l.width / 2;
  o.height = l.height / 2;
  o.grey.resize(size_t(o.width) * o.height);
  o.mask.resize(o.grey.size());
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      const size_t a = size_t(2 * y) * l.width + 2 * x, b = a + size_t(l.width);
      o.grey[size_t(y) * o.width + x] = 0.25f * (l.grey[a] + l.grey[a + 1] + l.grey[b] + l.grey[b + 1]);
      o.mask[size_t(y) * o.width + x] = 0.25f * (l.mask[a] + l.mask[a + 1] + l.mask[b] + l.mask[b + 1]);
    }
  gradients(o);
  return o;
}

// Bilinear sample of `v` at continuous pixel (x, y) (pixel centres at integers); false outside
// the interior where all four neighbours exist.
inline bool sample(const Level& l, const std::vector<float>& v, double x, double y, double& out) {
  if (!(x >= 0.0 && y >= 0.0 && x <= l.width - 1.000001 && y <= l.height - 1.000001)) return false;
  const int x0 = int(x), y0 = int(y);
  const double ax = x - x0, ay = y - y0;
  const size_t i = size_t(y0) * l.width + x0;
  out = (1 - ay) * ((1 - ax) * v[i] + ax * v[i + 1]) + ay * ((1 - ax) * v[i + l.width] + ax * v[i + l.width + 1]);
  return true;
}

constexpr double kInside = 0.999;

struct Point {
  double u = 0, v = 0;  // level-0 pixel of view a
  Eigen::Vector3d x;    // camera a
};

// View a's side of one pyramid level: the points on every step-th pixel whose reference
// sample lies wholly inside view a's mask (a bilinear sample that touches a background pixel
// mixes the background into the intensity: the silhouette is not the object's texture), with
// that reference intensity. It does not depend on the pose, so it is built once per level.
struct LevelPoints {
  std::vector<Eigen::Vector3d> x;  // camera a
  std::vector<double> ref;
};

LevelPoints level_points(const Level& la, const std::vector<Point>& pts, double s, int step) {
  LevelPoints lp;
  for (const Point& p : pts) {
    if (step > 1 && (int(p.u) % step != 0 || int(p.v) % step != 0)) continue;
    const double ua = (p.u + 0.5) * s - 0.5, va = (p.v + 0.5) * s - 0.5;
    double ref = 0.0, ma = 0.0;
    if (!sample(la, la.mask, ua, va, ma) || ma < kInside || !sample(la, la.grey, ua, va, ref)) continue;
    lp.x.push_back(p.x);
    lp.ref.push_back(ref);
  }
  return lp;
}

struct Eval {
  std::vector<double> r;                       // residual per point (valid ones)
  std::vector<Eigen::Matrix<double, 6, 1>> j;  // its Jacobian (with_jacobian)
  std::vector<uint8_t> valid;                  // the warped sample lies wholly inside view b's mask
  int count = 0;                               // valid points
};

// Residuals (and Jacobians w.r.t. a left perturbation [w, v] of cam_b_from_cam_a) at the level
// of scale s. Serial: an OpenMP loop here, beside the network's threads on a loaded machine,
// took 11x the serial time (13.2 vs 1.2 s per 60-frame video).
void evaluate(const Level& lb, const LevelPoints& lp, const core::PinholeCamera& cam_b, double s,
              const core::Rigid3d& pose, bool with_jacobian, Eval& e) {
  const int64_t n = int64_t(lp.x.size());
  e.r.assign(size_t(n), 0.0);
  e.valid.assign(size_t(n), 0);
  if (with_jacobian) e.j.resize(size_t(n));
  const double fx = cam_b.fx * s, fy = cam_b.fy * s, cx = (cam_b.cx + 0.5) * s - 0.5, cy = (cam_b.cy + 0.5) * s - 0.5;
  const Eigen::Matrix3d rot = pose.rotation;
  const Eigen::Vector3d tr = pose.translation;
  for (int64_t k = 0; k < n; ++k) {
    const Eigen::Vector3d y = rot * lp.x[size_t(k)] + tr;
    if (!(y.z() > 1e-9)) continue;
    const double iz = 1.0 / y.z();
    const double px = fx * y.x() * iz + cx, py = fy * y.y() * iz + cy;
    double m = 0.0, val = 0.0;
    if (!sample(lb, lb.mask, px, py, m) || m < kInside || !sample(lb, lb.grey, px, py, val)) continue;
    e.r[size_t(k)] = val - lp.ref[size_t(k)];
    e.valid[size_t(k)] = 1;
    if (!with_jacobian) continue;
    double gx = 0.0, gy = 0.0;
    sample(lb, lb.gx, px, py, gx);
    sample(lb, lb.gy, px, py, gy);
    // dI/dY through the projection.
    const Eigen::Vector3d g(gx * fx * iz, gy * fy * iz, -(gx * fx * y.x() + gy * fy * y.y()) * iz * iz);
    e.j[size_t(k)].head<3>() = y.cross(g);  // dY/dw = -[Y]x, so g^T (-[Y]x) = (Y x g)^T
    e.j[size_t(k)].tail<3>() = g;
  }
  e.count = 0;
  for (uint8_t v : e.valid) e.count += v;
}

double huber_cost(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 0.5 * r * r : k * (a - 0.5 * k);
}

// 1.4826 x the median absolute residual of the valid points (at least 1e-4).
double robust_scale(const Eval& e) {
  std::vector<double> a;
  a.reserve(size_t(e.count));
  for (size_t i = 0; i < e.r.size(); ++i)
    if (e.valid[i]) a.push_back(std::abs(e.r[i]));
  return std::max(1.4826 * core::median(std::move(a)), 1e-4);
}

}  // namespace

GreyPyramid build_grey_pyramid(const uint8_t* pixels, int width, int height, int channels,
                               const std::vector<uint8_t>& mask, int levels) {
  HOST3R_CHECK(pixels != nullptr && width > 0 && height > 0 && (channels == 1 || channels >= 3));
  HOST3R_CHECK(mask.empty() || mask.size() == size_t(width) * height);
  GreyPyramid p;
  Level l0;
  l0.width = width;
  l0.height = height;
  l0.grey.resize(size_t(width) * height);
  l0.mask.resize(l0.grey.size());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t i = size_t(y) * width + x;
      const uint8_t* px = pixels + i * size_t(channels);
      const float g = channels == 1 ? float(px[0]) : 0.299f * px[0] + 0.587f * px[1] + 0.114f * px[2];
      l0.grey[i] = g / 255.0f;
      l0.mask[i] = mask.empty() || mask[i] ? 1.0f : 0.0f;
    }
  gradients(l0);
  p.levels.push_back(std::move(l0));
  while (int(p.levels.size()) < levels && p.levels.back().width >= 16 && p.levels.back().height >= 16)
    p.levels.push_back(half(p.levels.back()));
  return p;
}

PhotometricResult refine_photometric(const GreyPyramid& a, const GreyPyramid& b, const core::Pointmap& pts_a,
                                     const std::vector<uint8_t>& mask_a, const core::PinholeCamera& camera_a,
                                     const core::PinholeCamera& camera_b, const core::Rigid3d& start,
                                     const PhotometricOptions& options) {
  options.check();
  PhotometricResult res;
  res.cam_b_from_cam_a = start;
  HOST3R_CHECK(!a.levels.empty() && !b.levels.empty());
  HOST3R_CHECK(pts_a.width == a.levels[0].width && pts_a.height == a.levels[0].height);
  HOST3R_CHECK(mask_a.empty() || mask_a.size() == pts_a.num_pixels());
  std::vector<Point> pts;
  for (int v = 0; v < pts_a.height; ++v)
    for (int u = 0; u < pts_a.width; ++u) {
      const size_t i = size_t(v) * pts_a.width + u;
      if (!mask_a.empty() && !mask_a[i]) continue;
      const double z = pts_a.at(u, v).z();
      if (!std::isfinite(z) || !(z > 0.0)) continue;
      pts.push_back({double(u), double(v),
                     Eigen::Vector3d(z * (u - camera_a.cx) / camera_a.fx, z * (v - camera_a.cy) / camera_a.fy, z)});
    }
  if (int(pts.size()) < options.min_pixels) {
    res.failure = "too few points in view a's mask";
    return res;
  }
  const int levels = std::min({options.levels, int(a.levels.size()), int(b.levels.size())});
  // The finest level's points serve its iterations and the acceptance test below.
  const LevelPoints lp0 = level_points(a.levels[0], pts, 1.0, options.stride);
  core::Rigid3d pose = start;
  Eval e;
  for (int l = levels - 1; l >= 0; --l) {
    const Level& lb = b.levels[size_t(l)];
    const double s = std::ldexp(1.0, -l);
    const LevelPoints coarse =
        l > 0 ? level_points(a.levels[size_t(l)], pts, s, std::max(options.stride, 1 << l)) : LevelPoints{};
    const LevelPoints& lp = l > 0 ? coarse : lp0;
    double last_cost = std::numeric_limits<double>::infinity();
    core::Rigid3d last_pose = pose;
    for (int it = 0; it < options.iterations; ++it) {
      evaluate(lb, lp, camera_b, s, pose, true, e);
      if (e.count < options.min_pixels) {
        // A coarse level may hold too few whole-inside samples of a small object: go finer.
        if (l > 0 && it == 0) break;
        res.failure = "too few residuals (view a's points leave view b's mask) at pyramid level " + std::to_string(l);
        return res;
      }
      const double k = options.huber_k * robust_scale(e);
      Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      double cost = 0.0;
      for (size_t i = 0; i < e.r.size(); ++i) {
        if (!e.valid[i]) continue;
        const double ar = std::abs(e.r[i]);
        const double w = ar <= k ? 1.0 : k / ar;
        h.selfadjointView<Eigen::Lower>().rankUpdate(e.j[i], w);
        g += w * e.r[i] * e.j[i];
        cost += huber_cost(e.r[i], k);
      }
      cost /= double(e.count);
      if (cost > last_cost) {  // the last step raised the cost: undo it and go finer
        pose = last_pose;
        break;
      }
      last_cost = cost;
      last_pose = pose;
      h = h.selfadjointView<Eigen::Lower>();
      h.diagonal() *= 1.0 + 1e-6;
      const Eigen::Matrix<double, 6, 1> dx = -h.ldlt().solve(g);
      if (!dx.allFinite()) break;
      const Eigen::Matrix3d dr = core::so3::exp(dx.head<3>());
      pose = core::Rigid3d(dr * pose.rotation, dr * pose.translation + dx.tail<3>());
      ++res.iterations;
      if (dx.norm() < 1e-8) break;
    }
  }
  // Accept: the robust cost at the finest level, over the pixels valid under both poses, with
  // the start's robust scale.
  Eval e0, e1;
  evaluate(b.levels[0], lp0, camera_b, 1.0, start, false, e0);
  evaluate(b.levels[0], lp0, camera_b, 1.0, pose, false, e1);
  if (e0.count < 6) {
    res.failure = "too few residuals at the start pose";
    return res;
  }
  const double k = options.huber_k * robust_scale(e0);
  double c0 = 0.0, c1 = 0.0;
  int n = 0;
  for (size_t i = 0; i < e0.r.size(); ++i) {
    if (!e0.valid[i] || !e1.valid[i]) continue;
    c0 += huber_cost(e0.r[i], k);
    c1 += huber_cost(e1.r[i], k);
    ++n;
  }
  res.pixels = n;
  res.change_deg = core::rad_to_deg(core::so3::geodesic_distance(start.rotation, pose.rotation));
  if (n < options.min_pixels) {
    res.failure = "too few pixels valid under both the start and the refined pose";
    return res;
  }
  res.cost_before = c0 / n;
  res.cost_after = c1 / n;
  if (!(res.cost_after < res.cost_before)) {
    res.failure = "the refinement did not lower the photometric cost";
    return res;
  }
  if (res.change_deg > options.max_change_deg) {
    res.failure = "the refinement turned the pose by more than max_change_deg";
    return res;
  }
  res.ok = true;
  res.cam_b_from_cam_a = pose;
  return res;
}

}  // namespace host3r::infer
