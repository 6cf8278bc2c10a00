#pragma once
// Test-only ground truth: casts the ray through every pixel centre of a view against the
// triangles of posed meshes, in double precision (Moller and Trumbore 1997), and flags pixels
// whose centre lies within `margin_px` of a change of visible instance (where a rasteriser's
// sub-pixel snapping may legitimately pick the other surface).
#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "render/projection.h"

namespace host3r::render::testing {

struct PosedMesh {
  const core::TriangleMesh* mesh = nullptr;
  Eigen::Matrix4d world_from_mesh = Eigen::Matrix4d::Identity();
  uint16_t label = 1;
};

struct ReferencePixel {
  double depth = 0;      // camera-frame Z of the nearest hit, 0 if none
  int instance = -1;     // index into the meshes, -1 if none
  int face = -1;
  uint16_t label = 0;
  Eigen::Vector3d face_normal_cam = Eigen::Vector3d::Zero();  // geometric, unit, facing the camera
  bool ambiguous = false;  // a ray offset by +-margin_px in u or v hits another instance
};

struct ReferenceImage {
  int width = 0;
  int height = 0;
  std::vector<ReferencePixel> pixels;
  const ReferencePixel& at(int u, int v) const { return pixels[static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u)]; }
};

// All vertices must be in front of the camera (Z > 0).
ReferenceImage raycast(const std::vector<PosedMesh>& meshes, const Intrinsics& intrinsics,
                       const Eigen::Matrix4d& cam_from_world, double margin_px = 1.0 / 32.0);

}  // namespace host3r::render::testing
