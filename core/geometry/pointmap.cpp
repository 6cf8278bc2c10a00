#include "core/geometry/pointmap.h"

#include "core/util/check.h"

#include <cmath>

namespace host3r::core {

namespace {
std::vector<uint8_t> resolve_mask(const Pointmap& pointmap, std::span<const uint8_t> mask) {
  if (mask.empty()) return pointmap_valid_mask(pointmap);
  HOST3R_CHECK_MSG(mask.size() == pointmap.num_pixels(), "mask has {} pixels, pointmap {}",
                   mask.size(), pointmap.num_pixels());
  return {mask.begin(), mask.end()};
}
}  // namespace

std::vector<uint8_t> depth_valid_mask(std::span<const float> depth, int width, int height) {
  HOST3R_CHECK_MSG(depth.size() == static_cast<size_t>(width) * height,
                   "depth has {} values, expected {} x {}", depth.size(), width, height);
  std::vector<uint8_t> mask(depth.size());
  for (size_t i = 0; i < depth.size(); ++i) mask[i] = valid_depth(depth[i]) ? 1 : 0;
  return mask;
}

std::vector<uint8_t> pointmap_valid_mask(const Pointmap& pointmap) {
  HOST3R_CHECK(pointmap.xyz.size() == pointmap.num_pixels() * 3);
  std::vector<uint8_t> mask(pointmap.num_pixels());
  for (size_t i = 0; i < mask.size(); ++i) {
    const float* p = pointmap.xyz.data() + 3 * i;
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    const bool nonzero = p[0] != 0.0f || p[1] != 0.0f || p[2] != 0.0f;
    mask[i] = finite && nonzero ? 1 : 0;
  }
  return mask;
}

Pointmap depth_to_pointmap(std::span<const float> depth, int width, int height,
                           const PinholeCamera& camera) {
  HOST3R_CHECK_MSG(camera.width == width && camera.height == height,
                   "camera is {} x {}, depth {} x {}", camera.width, camera.height, width, height);
  HOST3R_CHECK_MSG(depth.size() == static_cast<size_t>(width) * height,
                   "depth has {} values, expected {} x {}", depth.size(), width, height);
  Pointmap out(width, height);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const float d = depth[static_cast<size_t>(v) * width + u];
      if (!valid_depth(d)) continue;
      out.at(u, v) = camera.unproject(Eigen::Vector2d(u, v), d).cast<float>();
    }
  }
  return out;
}

Pointmap transform_pointmap(const Pointmap& pointmap, const Rigid3d& dst_from_src,
                            std::span<const uint8_t> mask) {
  const std::vector<uint8_t> valid = resolve_mask(pointmap, mask);
  Pointmap out(pointmap.width, pointmap.height);
  for (size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i]) continue;
    const float* p = pointmap.xyz.data() + 3 * i;
    const Eigen::Vector3d q = dst_from_src * Eigen::Vector3d(p[0], p[1], p[2]);
    for (int c = 0; c < 3; ++c) out.xyz[3 * i + c] = static_cast<float>(q[c]);
  }
  return out;
}

Pointmap pointmap_in_other_view(const Pointmap& pointmap_n, const Rigid3d& cam_n_from_world,
                                const Rigid3d& cam_m_from_world, std::span<const uint8_t> mask) {
  return transform_pointmap(pointmap_n, cam_m_from_world * cam_n_from_world.inverse(), mask);
}

std::vector<float> pointmap_depth(const Pointmap& pointmap, std::span<const uint8_t> mask) {
  const std::vector<uint8_t> valid = resolve_mask(pointmap, mask);
  std::vector<float> depth(valid.size(), 0.0f);
  for (size_t i = 0; i < valid.size(); ++i)
    if (valid[i]) depth[i] = pointmap.xyz[3 * i + 2];
  return depth;
}

Eigen::Matrix3Xd pointmap_points(const Pointmap& pointmap, std::span<const uint8_t> mask,
                                 std::vector<int>* pixel_index) {
  const std::vector<uint8_t> valid = resolve_mask(pointmap, mask);
  Eigen::Index count = 0;
  for (uint8_t m : valid) count += m ? 1 : 0;
  Eigen::Matrix3Xd points(3, count);
  if (pixel_index) pixel_index->clear();
  Eigen::Index k = 0;
  for (size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i]) continue;
    const float* p = pointmap.xyz.data() + 3 * i;
    points.col(k++) = Eigen::Vector3d(p[0], p[1], p[2]);
    if (pixel_index) pixel_index->push_back(static_cast<int>(i));
  }
  return points;
}

}  // namespace host3r::core
