#pragma once
// Truncated signed distance fusion of depth maps (Curless & Levoy, "A Volumetric Method for
// Building Complex Models from Range Images", SIGGRAPH 1996) in the given poses.
// Per voxel centre x and frame i with x in front of the camera and inside the image, with
// d = depth at the nearest pixel and z the depth of x:
//   d > 0 and d - z >= -truncation:  observation min(1, (d - z) / truncation), weight w
//                                    (w = the "confidence" channel when present, else 1);
//   d = 0 and the pixel is background in the mask:  free space, observation +1, weight
//                                    `free_space_weight` (needs masks; off when 0);
//   otherwise no observation. The field is the weighted mean times truncation (metres,
//   negative inside), NaN where unobserved; the mesh is its zero level (marching_cubes.h),
//   small components removed, coloured from the frames.
// The volume is the depth's box (frame_ops.h depth_bounds) grown by 2 truncations, with
// `resolution` cells on its longest side.
#include "core/geometry/triangle_mesh.h"
#include "recon/marching_cubes.h"
#include "recon/recon_input.h"

namespace host3r::recon {

struct TsdfOptions {
  int resolution = 160;
  double truncation_voxels = 4.0;  // truncation distance in final voxels
  double free_space_weight = 1.0;
  bool use_confidence = true;
  double min_component_fraction = 0.05;
  bool colorize = true;
  void check() const;
};

struct TsdfStats {
  double voxel = 0;
  double truncation = 0;
  int64_t observed_voxels = 0;
  int64_t total_voxels = 0;
  bool confidence_used = false;
};

VoxelGrid tsdf_field(const ReconInput& input, const TsdfOptions& options, TsdfStats* stats = nullptr);

core::TriangleMesh tsdf_fusion(const ReconInput& input, const TsdfOptions& options, TsdfStats* stats = nullptr);

}  // namespace host3r::recon
