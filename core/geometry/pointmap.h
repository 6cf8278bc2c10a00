#pragma once
// Pointmaps: per-pixel 3-D points, float32 H x W x 3, row-major (index (v * W + u) * 3 + c),
// metres, in some camera's frame (shared/design/ARCHITECTURE.md):
//   from depth:        X^n(u, v) = K^-1 [u d, v d, d]^T,  d = depth(u, v) along the optical axis
//   between frames:    X^{n,m} = cam_m_from_world * world_from_cam_n * X^n
// Depth is float32 H x W metres with 0 (or any non-finite / negative value) = no surface.
// Invalid pixels are stored as (0, 0, 0) and flagged 0 in the validity mask (uint8 H x W, 1 = valid).
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace host3r::core {

struct Pointmap {
  int width = 0;
  int height = 0;
  std::vector<float> xyz;  // height * width * 3

  Pointmap() = default;
  Pointmap(int w, int h) : width(w), height(h), xyz(static_cast<size_t>(w) * h * 3, 0.0f) {}

  size_t num_pixels() const { return static_cast<size_t>(width) * height; }
  Eigen::Map<Eigen::Vector3f> at(int u, int v) {
    return Eigen::Map<Eigen::Vector3f>(xyz.data() + (static_cast<size_t>(v) * width + u) * 3);
  }
  Eigen::Map<const Eigen::Vector3f> at(int u, int v) const {
    return Eigen::Map<const Eigen::Vector3f>(xyz.data() + (static_cast<size_t>(v) * width + u) * 3);
  }
};

// A depth value that describes a surface: finite and > 0.
inline bool valid_depth(float d) { return d > 0.0f && d < std::numeric_limits<float>::infinity(); }

// Validity mask of a depth image (1 where valid_depth). depth.size() must be width * height.
std::vector<uint8_t> depth_valid_mask(std::span<const float> depth, int width, int height);

// Validity mask of a pointmap: all components finite and not all zero.
std::vector<uint8_t> pointmap_valid_mask(const Pointmap& pointmap);

// Back-projects depth with the camera's intrinsics (camera.width/height must equal the depth
// size; checked). Invalid depth gives (0, 0, 0).
Pointmap depth_to_pointmap(std::span<const float> depth, int width, int height,
                           const PinholeCamera& camera);

// Applies dst_from_src to every pixel flagged valid in `mask` (empty = pointmap_valid_mask);
// the other pixels become (0, 0, 0). Computed in double, stored as float.
Pointmap transform_pointmap(const Pointmap& pointmap, const Rigid3d& dst_from_src,
                            std::span<const uint8_t> mask = {});

// X^{n,m}: view n's pointmap expressed in camera m's frame, from the two cam_from_world poses.
Pointmap pointmap_in_other_view(const Pointmap& pointmap_n, const Rigid3d& cam_n_from_world,
                                const Rigid3d& cam_m_from_world, std::span<const uint8_t> mask = {});

// Depth along camera's optical axis of each point (the z component), 0 where invalid.
std::vector<float> pointmap_depth(const Pointmap& pointmap, std::span<const uint8_t> mask = {});

// The valid points as a 3 x N double matrix, in row-major pixel order; `pixel_index`
// (optional) receives v * width + u of each column.
Eigen::Matrix3Xd pointmap_points(const Pointmap& pointmap, std::span<const uint8_t> mask = {},
                                 std::vector<int>* pixel_index = nullptr);

}  // namespace host3r::core
