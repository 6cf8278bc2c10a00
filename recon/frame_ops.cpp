#include "recon/frame_ops.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/check.h"

namespace host3r::recon {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kFar = 1e20f;

// 1-D squared distance transform of f (lower envelope of parabolas); "no target" is a large
// finite value so that the envelope arithmetic needs no special cases.
void dt_1d(const float* f, int n, float* d, std::vector<int>& v, std::vector<float>& z) {
  v.assign(n, 0);
  z.assign(n + 1, 0.0f);
  int k = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    float s = 0;
    while (true) {
      const int p = v[k];
      s = ((f[q] + float(q) * q) - (f[p] + float(p) * p)) / (2.0f * float(q - p));
      if (s > z[k]) break;
      --k;  // z[0] = -inf ends the loop at k = 0
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < float(q)) ++k;
    d[q] = float(q - v[k]) * float(q - v[k]) + f[v[k]];
  }
}

// Euclidean distance (pixels) from every pixel to the nearest pixel with target[i] != 0.
std::vector<float> distance_to(const std::vector<uint8_t>& target, int w, int h) {
  std::vector<float> g(size_t(w) * h), col(h), colout(h), row(w), rowout(w);
  std::vector<int> v;
  std::vector<float> z;
  for (size_t i = 0; i < g.size(); ++i) g[i] = target[i] ? 0.0f : kFar;
  for (int x = 0; x < w; ++x) {
    for (int y = 0; y < h; ++y) col[y] = g[size_t(y) * w + x];
    dt_1d(col.data(), h, colout.data(), v, z);
    for (int y = 0; y < h; ++y) g[size_t(y) * w + x] = colout[y];
  }
  for (int y = 0; y < h; ++y) {
    std::copy_n(g.begin() + size_t(y) * w, w, row.begin());
    dt_1d(row.data(), w, rowout.data(), v, z);
    for (int x = 0; x < w; ++x) g[size_t(y) * w + x] = std::sqrt(rowout[x]);
  }
  return g;
}

}  // namespace

std::vector<float> signed_distance_2d(const std::vector<uint8_t>& mask, int width, int height) {
  HOST3R_CHECK(mask.size() == size_t(width) * height);
  std::vector<uint8_t> inverse(mask.size());
  for (size_t i = 0; i < mask.size(); ++i) inverse[i] = mask[i] ? 0 : 1;
  const std::vector<float> to_fg = distance_to(mask, width, height);
  const std::vector<float> to_bg = distance_to(inverse, width, height);
  std::vector<float> sd(mask.size());
  const float big = float(width + height);
  for (size_t i = 0; i < mask.size(); ++i)
    sd[i] = mask[i] ? -(std::min(to_bg[i], big) - 0.5f) : std::min(to_fg[i], big) - 0.5f;
  return sd;
}

float sample_bilinear(const std::vector<float>& plane, int width, int height, double u, double v) {
  u = std::clamp(u, 0.0, double(width - 1));
  v = std::clamp(v, 0.0, double(height - 1));
  const int x0 = std::min(int(u), width - 2 < 0 ? 0 : width - 2), y0 = std::min(int(v), height - 2 < 0 ? 0 : height - 2);
  const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
  const double fx = u - x0, fy = v - y0;
  auto at = [&](int x, int y) { return double(plane[size_t(y) * width + x]); };
  return float((1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1)));
}

std::vector<float> render_depth(const core::TriangleMesh& mesh, const core::PinholeCamera& cam,
                                const core::Rigid3d& cam_from_world) {
  const int w = cam.width, h = cam.height;
  std::vector<float> zbuf(size_t(w) * h, kInf);
  std::vector<Eigen::Vector3d> pc(mesh.vertices.size());
  for (size_t i = 0; i < pc.size(); ++i) pc[i] = cam_from_world * mesh.vertices[i].cast<double>();
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d& a = pc[f[0]];
    const Eigen::Vector3d& b = pc[f[1]];
    const Eigen::Vector3d& c = pc[f[2]];
    if (a.z() <= 1e-6 || b.z() <= 1e-6 || c.z() <= 1e-6) continue;
    const Eigen::Vector2d pa = cam.project(a), pb = cam.project(b), pc2 = cam.project(c);
    const double area = (pb - pa).x() * (pc2 - pa).y() - (pb - pa).y() * (pc2 - pa).x();
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, int(std::ceil(std::min({pa.x(), pb.x(), pc2.x()}))));
    const int x1 = std::min(w - 1, int(std::floor(std::max({pa.x(), pb.x(), pc2.x()}))));
    const int y0 = std::max(0, int(std::ceil(std::min({pa.y(), pb.y(), pc2.y()}))));
    const int y1 = std::min(h - 1, int(std::floor(std::max({pa.y(), pb.y(), pc2.y()}))));
    const double iza = 1.0 / a.z(), izb = 1.0 / b.z(), izc = 1.0 / c.z();
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d p(x, y);
        const double wa = ((pb - p).x() * (pc2 - p).y() - (pb - p).y() * (pc2 - p).x()) / area;
        const double wb = ((pc2 - p).x() * (pa - p).y() - (pc2 - p).y() * (pa - p).x()) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < -1e-9 || wb < -1e-9 || wc < -1e-9) continue;
        const float z = float(1.0 / (wa * iza + wb * izb + wc * izc));
        float& d = zbuf[size_t(y) * w + x];
        if (z < d) d = z;
      }
  }
  return zbuf;
}

void colorize_from_frames(core::TriangleMesh& mesh, const ReconInput& input) {
  if (mesh.normals.size() != mesh.vertices.size()) core::compute_vertex_normals(mesh);
  const size_t nv = mesh.vertices.size();
  std::vector<Eigen::Vector3d> sum(nv, Eigen::Vector3d::Zero());
  std::vector<double> weight(nv, 0.0);
  for (const auto& f : input.frames) {
    const core::Rigid3d cam_from_world = f.world_from_cam.inverse();
    const std::vector<float> zbuf = render_depth(mesh, f.camera, cam_from_world);
    const int w = f.camera.width, h = f.camera.height;
#pragma omp parallel for schedule(static)
    for (int64_t i = 0; i < int64_t(nv); ++i) {
      const Eigen::Vector3d p = cam_from_world * mesh.vertices[i].cast<double>();
      if (p.z() <= 0) continue;
      const Eigen::Vector2d uv = f.camera.project(p);
      const int x = int(std::lround(uv.x())), y = int(std::lround(uv.y()));
      if (x < 0 || y < 0 || x >= w || y >= h) continue;
      const size_t pix = size_t(y) * w + x;
      if (f.has_mask() && !f.mask[pix]) continue;
      if (!(p.z() <= zbuf[pix] * 1.01 + 1e-4)) continue;
      const Eigen::Vector3d n = cam_from_world.rotation * mesh.normals[i].cast<double>();
      const double cosine = -n.dot(p.normalized());
      if (cosine <= 0.05) continue;
      const double wgt = cosine * cosine;
      Eigen::Vector3d c;
      for (int k = 0; k < 3; ++k) c[k] = f.rgb.at(x, y, k) / 255.0;
      sum[i] += wgt * c;
      weight[i] += wgt;
    }
  }
  mesh.colors.assign(nv, Eigen::Vector3f::Constant(0.5f));
  for (size_t i = 0; i < nv; ++i)
    if (weight[i] > 0) mesh.colors[i] = (sum[i] / weight[i]).cast<float>();
}

Box3d depth_bounds(const ReconInput& input, double pad_fraction) {
  std::array<std::vector<double>, 3> coords;
  for (const auto& f : input.frames) {
    if (!f.has_depth()) continue;
    const int w = f.camera.width, h = f.camera.height;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t pix = size_t(y) * w + x;
        const float d = f.depth[pix];
        if (d <= 0 || (f.has_mask() && !f.mask[pix])) continue;
        const Eigen::Vector3d p = f.world_from_cam * f.camera.unproject(Eigen::Vector2d(x, y), d);
        for (int k = 0; k < 3; ++k) coords[k].push_back(p[k]);
      }
  }
  if (coords[0].empty())
    core::throw_input_error("{}: no frame has valid depth (depth/*.exr channel 'Z' > 0 inside the mask)",
                            input.dir.string());
  Box3d box;
  for (int k = 0; k < 3; ++k) {
    auto& c = coords[k];
    const size_t lo = size_t(0.005 * double(c.size() - 1)), hi = size_t(0.995 * double(c.size() - 1));
    std::nth_element(c.begin(), c.begin() + lo, c.end());
    box.min[k] = c[lo];
    std::nth_element(c.begin(), c.begin() + hi, c.end());
    box.max[k] = c[hi];
  }
  const Eigen::Vector3d pad = pad_fraction * box.extent().cwiseMax(1e-6);
  box.min -= pad;
  box.max += pad;
  return box;
}

Box3d cone_bounds(const ReconInput& input) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  struct Cone {
    Eigen::Vector3d centre, dir;
    double tan_radius;
  };
  std::vector<Cone> cones;
  for (const auto& f : input.frames) {
    HOST3R_CHECK(f.has_mask());
    const int w = f.camera.width, h = f.camera.height;
    double su = 0, sv = 0, n = 0;
    int x0 = w, x1 = -1, y0 = h, y1 = -1;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (f.mask[size_t(y) * w + x]) {
          su += x, sv += y, n += 1;
          x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    if (n == 0)
      core::throw_input_error("{}: mask of frame {} is empty (the visual hull needs the object in every mask)",
                              input.dir.string(), f.id);
    const Eigen::Vector3d ray_c = f.camera.ray({su / n, sv / n}).normalized();
    double max_angle = 0;
    for (const auto& uv : {Eigen::Vector2d(x0 - 0.5, y0 - 0.5), Eigen::Vector2d(x1 + 0.5, y0 - 0.5),
                           Eigen::Vector2d(x0 - 0.5, y1 + 0.5), Eigen::Vector2d(x1 + 0.5, y1 + 0.5)})
      max_angle = std::max(max_angle, std::acos(std::clamp(ray_c.dot(f.camera.ray(uv).normalized()), -1.0, 1.0)));
    const Eigen::Vector3d c = f.world_from_cam.translation, d = f.world_from_cam.rotation * ray_c;
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - d * d.transpose();
    a += p;
    b += p * c;
    cones.push_back({c, d, std::tan(std::min(max_angle, 1.4))});
  }
  if (std::abs(a.determinant()) < 1e-9)
    core::throw_input_error("{}: the masks' viewing rays do not meet (need views from at least two directions)",
                            input.dir.string());
  const Eigen::Vector3d centre = a.ldlt().solve(b);
  double half = 0;
  for (const auto& c : cones) half = std::max(half, 1.5 * (centre - c.centre).norm() * c.tan_radius);
  Box3d box;
  box.min = centre - Eigen::Vector3d::Constant(half);
  box.max = centre + Eigen::Vector3d::Constant(half);
  return box;
}

}  // namespace host3r::recon
