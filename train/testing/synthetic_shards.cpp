#include "train/testing/synthetic_shards.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/geometry/angles.h"
#include "core/util/rng.h"
#include "datagen/mv_shard.h"

namespace host3r::train::testing {

namespace {

datagen::MvView render_view(const Eigen::Matrix4d& cam_from_world, int w, int h) {
  const Eigen::Vector3d axes(0.06, 0.04, 0.03);
  datagen::MvView v;
  v.camera = core::PinholeCamera::from_fov_x(w, h, core::deg_to_rad(50.0));
  v.cam_from_world = cam_from_world;
  const Eigen::Matrix3d r = cam_from_world.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = cam_from_world.topRightCorner<3, 1>();
  const Eigen::Vector3d centre = -r.transpose() * t;  // camera centre in the world
  v.rgb.assign(size_t(3 * w * h), 0);
  v.depth.assign(size_t(w * h), 0.0f);
  v.mask.assign(size_t(w * h), 0);
  int64_t hand = 0, object = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d ray_cam = v.camera.ray(Eigen::Vector2d(x, y));
      const Eigen::Vector3d dir = r.transpose() * ray_cam;  // world, z_cam = 1 per unit
      const Eigen::Vector3d o = centre.cwiseQuotient(axes), d = dir.cwiseQuotient(axes);
      const double a = d.squaredNorm(), b = 2 * o.dot(d), c = o.squaredNorm() - 1;
      const double disc = b * b - 4 * a * c;
      if (disc < 0) continue;
      const double s = (-b - std::sqrt(disc)) / (2 * a);
      if (s <= 0) continue;
      const Eigen::Vector3d p = centre + s * dir;
      const size_t i = size_t(y * w + x);
      v.depth[i] = float(s);  // ray_cam has z = 1, so the parameter is the depth
      const bool is_hand = p.x() > 0;
      v.mask[i] = is_hand ? 1 : 2;
      (is_hand ? hand : object)++;
      for (int k = 0; k < 3; ++k)
        v.rgb[3 * i + size_t(k)] = uint8_t(std::clamp(128.0 + 1800.0 * p[k] + (is_hand ? 40 : -40), 0.0, 255.0));
    }
  v.hand_pixels = hand;
  v.object_pixels = object;
  v.hand_visibility = 1.0;
  v.object_visibility = 1.0;
  v.fov_deg = 50.0;
  return v;
}

}  // namespace

void write_synthetic_shards(const std::filesystem::path& dir, int scenes, int views, int width, int height,
                            uint64_t seed, int scenes_per_shard) {
  std::filesystem::create_directories(dir);
  std::vector<datagen::MvScene> batch;
  int shard = 0;
  for (int s = 0; s < scenes; ++s) {
    core::Rng rng(seed, uint64_t(s));
    datagen::MvScene scene;
    scene.spec.index = uint64_t(s);
    scene.spec.seed = seed;
    scene.spec.category = "ellipsoid";
    scene.spec.object_name = "synthetic";
    scene.spec.resolution = {width, height};
    scene.spec.hand_shape = Eigen::VectorXd::Zero(10);
    scene.spec.hand_keypoints.assign(datagen::kNumHandKeypoints, Eigen::Vector3d::Zero());
    for (int v = 0; v < views; ++v) {
      const double az = rng.uniform(0, 2 * M_PI), el = rng.uniform(-1.0, 1.0), dist = rng.uniform(0.25, 0.35);
      const Eigen::Vector3d eye(dist * std::cos(el) * std::cos(az), dist * std::cos(el) * std::sin(az),
                                dist * std::sin(el));
      const Eigen::Matrix4d cfw =
          datagen::look_at_cam_from_world(eye, Eigen::Vector3d::Zero(), rng.uniform(-0.3, 0.3));
      datagen::MvView view = render_view(cfw, width, height);
      view.object_visibility = rng.uniform(0.2, 1.0);
      scene.views.push_back(std::move(view));
    }
    batch.push_back(std::move(scene));
    if (int(batch.size()) == scenes_per_shard || s + 1 == scenes) {
      datagen::write_mv_shard(dir / fmt::format("shard_{:05d}.h5", shard), batch, shard,
                              int64_t(s + 1 - int(batch.size())), "synthetic", 1);
      batch.clear();
      ++shard;
    }
  }
}

}  // namespace host3r::train::testing
