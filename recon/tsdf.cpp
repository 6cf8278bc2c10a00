#include "recon/tsdf.h"

#include <cmath>

#include "core/util/check.h"
#include "core/util/log.h"
#include "recon/frame_ops.h"

namespace host3r::recon {

void TsdfOptions::check() const {
  if (resolution < 8 || resolution > 1024) core::throw_input_error("tsdf resolution must be in [8, 1024], got {}", resolution);
  if (!(truncation_voxels >= 1 && truncation_voxels <= 64))
    core::throw_input_error("tsdf truncation must be in [1, 64] voxels, got {}", truncation_voxels);
  if (!(free_space_weight >= 0)) core::throw_input_error("tsdf free-space weight must be >= 0, got {}", free_space_weight);
  if (!(min_component_fraction >= 0 && min_component_fraction <= 1))
    core::throw_input_error("tsdf min component fraction must be in [0, 1], got {}", min_component_fraction);
}

VoxelGrid tsdf_field(const ReconInput& input, const TsdfOptions& options, TsdfStats* stats) {
  options.check();
  if (!input.has_depth())
    core::throw_input_error("{}: TSDF fusion needs depth (folder depth/ with %010d.exr channel 'Z' is missing)",
                            input.dir.string());
  Box3d box = depth_bounds(input, 0.0);
  double voxel = box.extent().maxCoeff() / options.resolution;
  const double trunc = options.truncation_voxels * voxel;
  box.min -= Eigen::Vector3d::Constant(2 * trunc);
  box.max += Eigen::Vector3d::Constant(2 * trunc);
  voxel = box.extent().maxCoeff() / options.resolution;
  const Eigen::Vector3d e = box.extent();
  const Eigen::Vector3i dims(int(std::ceil(e.x() / voxel)) + 1, int(std::ceil(e.y() / voxel)) + 1,
                             int(std::ceil(e.z() / voxel)) + 1);
  VoxelGrid grid(dims, box.min, voxel, 0.0f);
  std::vector<float> weight(grid.values.size(), 0.0f);
  TsdfStats st;
  st.voxel = voxel;
  st.truncation = trunc;
  st.total_voxels = grid.size();
  st.confidence_used = options.use_confidence && !input.frames[0].confidence.empty();
  const float free_w = input.has_masks() ? float(options.free_space_weight) : 0.0f;
  for (const auto& f : input.frames) {
    const core::Rigid3d cw = f.world_from_cam.inverse();
    const Eigen::Matrix3f r = cw.rotation.cast<float>();
    const Eigen::Vector3f t = cw.translation.cast<float>();
    const int w = f.camera.width, h = f.camera.height;
    const bool conf = st.confidence_used && !f.confidence.empty();
#pragma omp parallel for schedule(static)
    for (int k = 0; k < dims.z(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i) {
          const Eigen::Vector3f p = r * grid.point(i, j, k).cast<float>() + t;
          if (p.z() <= 1e-6f) continue;
          const int x = int(std::lround(f.camera.fx * p.x() / p.z() + f.camera.cx));
          const int y = int(std::lround(f.camera.fy * p.y() / p.z() + f.camera.cy));
          if (x < 0 || y < 0 || x >= w || y >= h) continue;
          const size_t pix = size_t(y) * w + x;
          const float d = f.depth[pix];
          float obs, wgt;
          if (d > 0) {
            const float sdf = d - p.z();
            if (sdf < -float(trunc)) continue;
            obs = std::min(1.0f, sdf / float(trunc));
            wgt = conf ? std::max(f.confidence[pix], 0.0f) : 1.0f;
          } else if (free_w > 0 && !f.mask[pix]) {
            obs = 1.0f;
            wgt = free_w;
          } else {
            continue;
          }
          if (wgt <= 0) continue;
          const int64_t idx = grid.index(i, j, k);
          const float w0 = weight[idx];
          grid.values[idx] = (grid.values[idx] * w0 + obs * wgt) / (w0 + wgt);
          weight[idx] = w0 + wgt;
        }
  }
  for (size_t idx = 0; idx < grid.values.size(); ++idx) {
    if (weight[idx] > 0) {
      grid.values[idx] *= float(trunc);
      ++st.observed_voxels;
    } else {
      grid.values[idx] = std::numeric_limits<float>::quiet_NaN();
    }
  }
  HOST3R_LOG_INFO("tsdf: {} x {} x {} voxels ({:.2f} mm, truncation {:.2f} mm), {} observed, {} frames{}", dims.x(),
                  dims.y(), dims.z(), voxel * 1e3, trunc * 1e3, st.observed_voxels, input.frames.size(),
                  st.confidence_used ? ", confidence-weighted" : "");
  if (stats) *stats = st;
  return grid;
}

core::TriangleMesh tsdf_fusion(const ReconInput& input, const TsdfOptions& options, TsdfStats* stats) {
  const VoxelGrid field = tsdf_field(input, options, stats);
  core::TriangleMesh mesh = keep_large_components(marching_cubes(field, 0.0f), options.min_component_fraction);
  if (mesh.faces.empty()) core::throw_input_error("{}: the fused TSDF has no surface", input.dir.string());
  mesh.name = "tsdf of " + input.dir.string();
  if (options.colorize) colorize_from_frames(mesh, input);
  return mesh;
}

}  // namespace host3r::recon
