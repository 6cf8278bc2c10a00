#include "infer/testing/synthetic_scene.h"

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/geometry/umeyama.h"
#include "core/util/check.h"

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

namespace host3r::infer {

std::vector<core::Rigid3d> make_orbit_cameras(const OrbitSceneOptions& options, core::Rng& rng) {
  std::vector<core::Rigid3d> out;
  out.reserve(options.num_frames);
  for (int k = 0; k < options.num_frames; ++k) {
    const Eigen::Vector3d dir = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    const double dist = options.distance * (1.0 + options.distance_jitter * rng.uniform(-1.0, 1.0));
    const Eigen::Vector3d center = dist * dir;
    const Eigen::Vector3d target(rng.normal(0, options.look_jitter), rng.normal(0, options.look_jitter),
                                 rng.normal(0, options.look_jitter));
    const Eigen::Vector3d z = (target - center).normalized();
    const Eigen::Vector3d up = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    const Eigen::Vector3d x = up.cross(z).normalized();
    const Eigen::Vector3d y = z.cross(x);
    Eigen::Matrix3d world_from_cam_r;
    world_from_cam_r << x, y, z;
    out.push_back(core::Rigid3d(world_from_cam_r, center).inverse());
  }
  return out;
}

std::vector<PairEdge> make_relative_edges(const std::vector<core::Rigid3d>& cam_from_world,
                                          const std::vector<std::pair<int, int>>& pairs,
                                          const EdgeCorruption& corruption, core::Rng& rng,
                                          std::vector<char>* is_outlier) {
  std::vector<PairEdge> edges;
  if (is_outlier) is_outlier->assign(pairs.size(), 0);
  for (size_t k = 0; k < pairs.size(); ++k) {
    const auto [i, j] = pairs[k];
    PairEdge e;
    e.i = i;
    e.j = j;
    e.cam_i_from_cam_j = cam_from_world[i] * cam_from_world[j].inverse();
    const double len = e.cam_i_from_cam_j.translation.norm();
    if (rng.bernoulli(corruption.outlier_fraction)) {
      e.cam_i_from_cam_j.rotation = core::so3::random_rotation(rng);
      e.cam_i_from_cam_j.translation = len * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
      if (is_outlier) (*is_outlier)[k] = 1;
    } else {
      if (corruption.rotation_sigma_deg > 0.0)
        e.cam_i_from_cam_j.rotation =
            core::so3::random_perturbation(rng, corruption.rotation_sigma_deg * core::kRadPerDeg) * e.cam_i_from_cam_j.rotation;
      if (corruption.translation_sigma > 0.0)
        e.cam_i_from_cam_j.translation +=
            corruption.translation_sigma * len * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    }
    e.num_correspondences = 1000;
    e.num_inliers = 1000;
    e.inlier_ratio = 1.0;
    edges.push_back(e);
  }
  return edges;
}

core::Pointmap sphere_pointmap(const core::PinholeCamera& camera, const core::Rigid3d& cam_from_world,
                               const Eigen::Vector3d& center_world, double radius) {
  core::Pointmap pm(camera.width, camera.height);
  const Eigen::Vector3d c = cam_from_world * center_world;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      // Ray X = s r with r the z = 1 ray: |s r - c|^2 = radius^2, nearest positive root.
      const Eigen::Vector3d r = camera.ray(Eigen::Vector2d(u, v));
      const double a = r.squaredNorm(), b = -2.0 * r.dot(c), q = c.squaredNorm() - radius * radius;
      const double disc = b * b - 4.0 * a * q;
      if (disc < 0.0) continue;
      const double s = (-b - std::sqrt(disc)) / (2.0 * a);
      if (!(s > 0.0)) continue;
      pm.at(u, v) = (s * r).cast<float>();
    }
  }
  return pm;
}

AlignedPoseErrors aligned_pose_errors(const std::vector<std::optional<core::Rigid3d>>& est,
                                      const std::vector<core::Rigid3d>& gt) {
  HOST3R_CHECK(est.size() == gt.size());
  const int n = static_cast<int>(gt.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (int i = 0; i < n; ++i) {
    HOST3R_CHECK_MSG(est[i].has_value(), "aligned_pose_errors: frame without an estimate");
    src.col(i) = est[i]->target_origin_in_source();
    dst.col(i) = gt[i].target_origin_in_source();
  }
  const core::AlignmentResult a = core::umeyama(src, dst);
  AlignedPoseErrors e;
  e.aligned = a.ok();
  for (int i = 0; i < n; ++i) {
    const core::Rigid3d aligned = e.aligned ? a.dst_from_src.transform_pose(*est[i]) : *est[i];
    const Eigen::Vector3d centre = e.aligned ? Eigen::Vector3d(a.dst_from_src * src.col(i)) : Eigen::Vector3d(src.col(i));
    e.rotation_deg.push_back(core::rad_to_deg(core::rotation_distance(aligned, gt[i])));
    e.position.push_back((centre - dst.col(i)).norm());
  }
  return e;
}

}  // namespace host3r::infer
