#include "recon/visual_hull.h"

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "core/util/log.h"
#include "recon/frame_ops.h"

namespace host3r::recon {
namespace {

struct Silhouette {
  Eigen::Matrix3f r;
  Eigen::Vector3f t;
  core::PinholeCamera cam;
  std::vector<float> sd;
};

// f at a world point; also the value used where a point is outside an image.
float hull_value(const std::vector<Silhouette>& sils, const Eigen::Vector3f& x) {
  float f = -std::numeric_limits<float>::infinity();
  for (const auto& s : sils) {
    const Eigen::Vector3f p = s.r * x + s.t;
    if (p.z() <= 1e-6f) return 1.0f;  // behind the camera: outside by a large margin
    const double u = s.cam.fx * p.x() / p.z() + s.cam.cx, v = s.cam.fy * p.y() / p.z() + s.cam.cy;
    // Outside the image: the distance past the border adds to the border pixel's distance.
    const double du = std::max({0.0, -u, u - (s.cam.width - 1)}), dv = std::max({0.0, -v, v - (s.cam.height - 1)});
    const float sd = sample_bilinear(s.sd, s.cam.width, s.cam.height, u, v) + float(std::hypot(du, dv));
    f = std::max(f, float(sd * p.z() / s.cam.fx));
  }
  return f;
}

Eigen::Vector3i dims_for(const Box3d& box, double voxel) {
  const Eigen::Vector3d e = box.extent();
  return Eigen::Vector3i(int(std::ceil(e.x() / voxel)) + 1, int(std::ceil(e.y() / voxel)) + 1,
                         int(std::ceil(e.z() / voxel)) + 1);
}

}  // namespace

void VisualHullOptions::check() const {
  if (resolution < 8 || resolution > 1024) core::throw_input_error("vh resolution must be in [8, 1024], got {}", resolution);
  if (coarse_resolution < 4 || coarse_resolution > resolution)
    core::throw_input_error("vh coarse resolution must be in [4, resolution = {}], got {}", resolution, coarse_resolution);
  if (!(min_component_fraction >= 0 && min_component_fraction <= 1))
    core::throw_input_error("vh min component fraction must be in [0, 1], got {}", min_component_fraction);
}

VoxelGrid visual_hull_field(const ReconInput& input, const VisualHullOptions& options, VisualHullStats* stats) {
  options.check();
  if (!input.has_masks())
    core::throw_input_error("{}: the visual hull needs masks (folder mask/ is missing)", input.dir.string());
  std::vector<Silhouette> sils;
  for (const auto& f : input.frames) {
    const core::Rigid3d cw = f.world_from_cam.inverse();
    sils.push_back({cw.rotation.cast<float>(), cw.translation.cast<float>(), f.camera,
                    signed_distance_2d(f.mask, f.camera.width, f.camera.height)});
  }
  Box3d box = input.has_depth() ? depth_bounds(input, 0.15) : cone_bounds(input);
  VisualHullStats st;
  double voxel = box.extent().maxCoeff() / options.coarse_resolution;
  VoxelGrid grid(dims_for(box, voxel), box.min, voxel, 0.0f);
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < grid.dims.z(); ++k)
    for (int j = 0; j < grid.dims.y(); ++j)
      for (int i = 0; i < grid.dims.x(); ++i) grid.at(i, j, k) = hull_value(sils, grid.point(i, j, k).cast<float>());
  st.evaluated_points += grid.size();
  st.levels = 1;

  // Shrink the box to the carved region.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
  const float near = float(voxel * std::sqrt(3.0));
  for (int k = 0; k < grid.dims.z(); ++k)
    for (int j = 0; j < grid.dims.y(); ++j)
      for (int i = 0; i < grid.dims.x(); ++i)
        if (grid.at(i, j, k) < near) {
          lo = lo.cwiseMin(grid.point(i, j, k));
          hi = hi.cwiseMax(grid.point(i, j, k));
        }
  if (!(lo.array() <= hi.array()).all())
    core::throw_input_error("{}: the visual hull is empty (the masks' cones do not intersect in the given poses)",
                            input.dir.string());
  box.min = lo - Eigen::Vector3d::Constant(2 * voxel);
  box.max = hi + Eigen::Vector3d::Constant(2 * voxel);
  const double final_voxel = box.extent().maxCoeff() / options.resolution;

  while (true) {
    const double next_voxel = std::max(final_voxel, 0.5 * grid.voxel);
    VoxelGrid fine(dims_for(box, next_voxel), box.min, next_voxel, 0.0f);
    const float margin = float(2.0 * grid.voxel * std::sqrt(3.0));
    int64_t evaluated = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : evaluated)
    for (int k = 0; k < fine.dims.z(); ++k)
      for (int j = 0; j < fine.dims.y(); ++j)
        for (int i = 0; i < fine.dims.x(); ++i) {
          const Eigen::Vector3d p = fine.point(i, j, k);
          const float coarse = grid.sample(p);
          if (std::isfinite(coarse) && std::abs(coarse) > margin) {
            fine.at(i, j, k) = coarse;
          } else {
            fine.at(i, j, k) = hull_value(sils, p.cast<float>());
            ++evaluated;
          }
        }
    st.evaluated_points += evaluated;
    ++st.levels;
    grid = std::move(fine);
    if (next_voxel <= final_voxel) break;
  }
  st.final_points = grid.size();
  st.voxel = grid.voxel;
  HOST3R_LOG_INFO("visual hull: {} levels, {} x {} x {} final samples ({:.2f} mm), {} evaluations of {} frames",
                  st.levels, grid.dims.x(), grid.dims.y(), grid.dims.z(), grid.voxel * 1e3, st.evaluated_points,
                  sils.size());
  if (stats) *stats = st;
  return grid;
}

core::TriangleMesh visual_hull(const ReconInput& input, const VisualHullOptions& options, VisualHullStats* stats) {
  const VoxelGrid field = visual_hull_field(input, options, stats);
  core::TriangleMesh mesh = keep_large_components(marching_cubes(field, 0.0f), options.min_component_fraction);
  if (mesh.faces.empty()) core::throw_input_error("{}: the visual hull has no surface", input.dir.string());
  mesh.name = "visual hull of " + input.dir.string();
  if (options.colorize) colorize_from_frames(mesh, input);
  return mesh;
}

}  // namespace host3r::recon
