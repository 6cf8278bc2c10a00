#include "render/testing/reference_raycaster.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/util/check.h"

namespace host3r::render::testing {
namespace {

// Ray from the origin along d; returns t (= Z since d.z = 1) or -1.
double intersect(const Eigen::Vector3d& d, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-300) return -1;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = -a;
  const double bu = s.dot(p) * inv;
  if (bu < 0 || bu > 1) return -1;
  const Eigen::Vector3d q = s.cross(e1);
  const double bv = d.dot(q) * inv;
  if (bv < 0 || bu + bv > 1) return -1;
  const double t = e2.dot(q) * inv;
  return t > 0 ? t : -1;
}

}  // namespace

ReferenceImage raycast(const std::vector<PosedMesh>& meshes, const Intrinsics& in, const Eigen::Matrix4d& cam_from_world,
                       double margin) {
  const int w = in.width, h = in.height;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  constexpr int kRays = 5;
  const std::array<Eigen::Vector2d, kRays> offsets = {Eigen::Vector2d(0, 0), Eigen::Vector2d(margin, 0),
                                                     Eigen::Vector2d(-margin, 0), Eigen::Vector2d(0, margin),
                                                     Eigen::Vector2d(0, -margin)};
  std::vector<std::array<double, kRays>> best_t(n);
  std::vector<std::array<int, kRays>> best_inst(n);
  for (auto& t : best_t) t.fill(std::numeric_limits<double>::infinity());
  for (auto& i : best_inst) i.fill(-1);
  ReferenceImage out;
  out.width = w;
  out.height = h;
  out.pixels.resize(n);

  for (size_t mi = 0; mi < meshes.size(); ++mi) {
    const auto& mesh = *meshes[mi].mesh;
    const Eigen::Matrix4d cam_from_mesh = cam_from_world * meshes[mi].world_from_mesh;
    std::vector<Eigen::Vector3d> vc(mesh.vertices.size());
    std::vector<Eigen::Vector2d> uv(mesh.vertices.size());
    for (size_t i = 0; i < vc.size(); ++i) {
      vc[i] = (cam_from_mesh * mesh.vertices[i].cast<double>().homogeneous()).head<3>();
      HOST3R_CHECK_MSG(vc[i].z() > 0, "reference ray caster needs every vertex in front of the camera");
      uv[i] = in.project(vc[i]);
    }
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      const auto& tri = mesh.faces[f];
      const Eigen::Vector3d& a = vc[static_cast<size_t>(tri[0])];
      const Eigen::Vector3d& b = vc[static_cast<size_t>(tri[1])];
      const Eigen::Vector3d& c = vc[static_cast<size_t>(tri[2])];
      Eigen::Vector2d lo = uv[static_cast<size_t>(tri[0])].cwiseMin(uv[static_cast<size_t>(tri[1])]).cwiseMin(uv[static_cast<size_t>(tri[2])]);
      Eigen::Vector2d hi = uv[static_cast<size_t>(tri[0])].cwiseMax(uv[static_cast<size_t>(tri[1])]).cwiseMax(uv[static_cast<size_t>(tri[2])]);
      const int u0 = std::max(0, int(std::floor(lo.x() - 1))), u1 = std::min(w - 1, int(std::ceil(hi.x() + 1)));
      const int v0 = std::max(0, int(std::floor(lo.y() - 1))), v1 = std::min(h - 1, int(std::ceil(hi.y() + 1)));
      Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
      if (normal.dot(a) > 0) normal = -normal;
      for (int v = v0; v <= v1; ++v) {
        for (int u = u0; u <= u1; ++u) {
          const size_t p = static_cast<size_t>(v) * static_cast<size_t>(w) + static_cast<size_t>(u);
          for (int r = 0; r < kRays; ++r) {
            const Eigen::Vector3d d((u + offsets[static_cast<size_t>(r)].x() - in.cx) / in.fx,
                                    (v + offsets[static_cast<size_t>(r)].y() - in.cy) / in.fy, 1.0);
            const double t = intersect(d, a, b, c);
            if (t > 0 && t < best_t[p][static_cast<size_t>(r)]) {
              best_t[p][static_cast<size_t>(r)] = t;
              best_inst[p][static_cast<size_t>(r)] = static_cast<int>(mi);
              if (r == 0) {
                auto& px = out.pixels[p];
                px.depth = t;
                px.instance = static_cast<int>(mi);
                px.face = static_cast<int>(f);
                px.label = meshes[mi].label;
                px.face_normal_cam = normal;
              }
            }
          }
        }
      }
    }
  }
  for (size_t p = 0; p < n; ++p) {
    for (int r = 1; r < kRays; ++r) {
      if (best_inst[p][static_cast<size_t>(r)] != best_inst[p][0]) out.pixels[p].ambiguous = true;
    }
  }
  return out;
}

}  // namespace host3r::render::testing
