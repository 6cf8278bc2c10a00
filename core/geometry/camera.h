#pragma once
// Pinhole camera, OpenCV convention (shared/design/ARCHITECTURE.md): camera frame x right,
// y down, z forward; pixel (u, v) has its centre at integer (u, v), so the image spans
// [-0.5, width - 0.5] x [-0.5, height - 0.5] and a centred principal point is
// ((width - 1) / 2, (height - 1) / 2). Focal lengths and principal point in pixels.
//   K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],  (u, v) = (fx x / z + cx, fy y / z + cy).
#include <Eigen/Core>

#include <string_view>

namespace host3r::core {

struct PinholeCamera {
  int width = 0;
  int height = 0;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;

  // Throws InputError naming `what` unless width, height > 0 and fx, fy > 0, all finite.
  void check(std::string_view what) const;

  Eigen::Matrix3d K() const;
  Eigen::Matrix3d K_inverse() const;
  static PinholeCamera from_K(const Eigen::Matrix3d& k, int width, int height);
  // Square pixels, centred principal point, horizontal field of view fov_x (radians, edge to edge).
  static PinholeCamera from_fov_x(int width, int height, double fov_x);

  // Pixel of a camera-frame point; requires z != 0 (points behind the camera project too,
  // test z > 0 with in_front()).
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const {
    const double iz = 1.0 / p_cam.z();
    return {fx * p_cam.x() * iz + cx, fy * p_cam.y() * iz + cy};
  }
  static bool in_front(const Eigen::Vector3d& p_cam) { return p_cam.z() > 0.0; }
  // True when the pixel lies inside the image area [-0.5, W - 0.5) x [-0.5, H - 0.5).
  bool in_image(const Eigen::Vector2d& uv) const {
    return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < width - 0.5 && uv.y() < height - 0.5;
  }
  // Point at depth `depth` (metres along the optical axis, z) through pixel uv: K^-1 [u d, v d, d].
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv, double depth) const {
    return {(uv.x() - cx) / fx * depth, (uv.y() - cy) / fy * depth, depth};
  }
  // Ray through uv with z = 1.
  Eigen::Vector3d ray(const Eigen::Vector2d& uv) const { return unproject(uv, 1.0); }

  // d(u, v) / d(x, y, z) at p_cam.
  Eigen::Matrix<double, 2, 3> project_jacobian_point(const Eigen::Vector3d& p_cam) const;
  // d(u, v) / d(fx, fy, cx, cy) at p_cam.
  Eigen::Matrix<double, 2, 4> project_jacobian_intrinsics(const Eigen::Vector3d& p_cam) const;

  // Intrinsics after resizing the image to new_width x new_height (the whole image is scaled;
  // pixel centres map as u' + 0.5 = s (u + 0.5)).
  PinholeCamera resized(int new_width, int new_height) const;
  // Intrinsics of the crop whose top-left pixel is (x0, y0) of this image, size w x h.
  // The crop may extend past the image (padding); only w, h > 0 is required.
  PinholeCamera cropped(int x0, int y0, int w, int h) const;

  // Edge-to-edge fields of view in radians (exact for off-centre principal points).
  double fov_x() const;
  double fov_y() const;
};

// Focal length (pixels) giving field of view `fov` (radians) across `size` pixels, centred.
double focal_from_fov(double fov, int size);

}  // namespace host3r::core
