#include "recon/testing/sphere_scene.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/geometry/angles.h"
#include "core/io/exr.h"
#include "core/util/fs.h"
#include "core/io/pose_file.h"
#include "render/shapes.h"

namespace host3r::recon::testing {

core::Rigid3d sphere_scene_pose(const SphereScene& s, int k) {
  const double az = 2 * M_PI * k / s.frames, el = core::deg_to_rad((k % 2 ? 1 : -1) * s.elevation_deg);
  const Eigen::Vector3d c = s.centre + s.distance * Eigen::Vector3d(std::cos(el) * std::cos(az), std::sin(el),
                                                                    std::cos(el) * std::sin(az));
  const Eigen::Vector3d z = (s.centre - c).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;
  return core::Rigid3d(r, c);
}

ReconInput make_sphere_input(const SphereScene& s) {
  ReconInput input;
  input.dir = "sphere-scene";
  for (int k = 0; k < s.frames; ++k) {
    ReconFrame f;
    f.id = k;
    f.camera = {s.width, s.height, s.focal, s.focal, (s.width - 1) / 2.0, (s.height - 1) / 2.0};
    f.world_from_cam = sphere_scene_pose(s, k);
    f.rgb = core::ImageU8(s.width, s.height, 3, 0);
    f.mask.assign(size_t(s.width) * s.height, 0);
    f.depth.assign(size_t(s.width) * s.height, 0.0f);
    const core::Rigid3d cam_from_world = f.world_from_cam.inverse();
    const Eigen::Vector3d oc = cam_from_world * s.centre;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        const Eigen::Vector3d d = f.camera.ray({double(x), double(y)}).normalized();
        const double b = d.dot(oc), disc = b * b - (oc.squaredNorm() - s.radius * s.radius);
        if (disc < 0) continue;
        const double t = b - std::sqrt(disc);
        const Eigen::Vector3d p = t * d;
        const size_t pix = size_t(y) * s.width + x;
        f.mask[pix] = 1;
        f.depth[pix] = float(p.z());
        const Eigen::Vector3d n = f.world_from_cam.rotation * (p - oc).normalized();
        for (int c = 0; c < 3; ++c) f.rgb.at(x, y, c) = uint8_t(std::lround(255 * (0.5 + 0.5 * n[c])));
      }
    input.frames.push_back(std::move(f));
  }
  return input;
}

core::TriangleMesh sphere_mesh(const SphereScene& s) {
  core::TriangleMesh mesh = render::make_icosphere(float(s.radius), 4);
  for (auto& v : mesh.vertices) v += s.centre.cast<float>();
  return mesh;
}

void write_input_folder(const ReconInput& input, const std::filesystem::path& dir) {
  core::ensure_directory(dir / "rgb");
  core::ensure_directory(dir / "mask");
  core::ensure_directory(dir / "depth");
  std::vector<core::FramePose> poses;
  for (const auto& f : input.frames) {
    core::write_image(dir / "rgb" / frame_file_name(f.id, "png"), f.rgb);
    if (f.has_mask()) {
      core::ImageU8 m(f.camera.width, f.camera.height, 1);
      for (size_t i = 0; i < f.mask.size(); ++i) m.data[i] = f.mask[i] ? 255 : 0;
      core::write_image(dir / "mask" / frame_file_name(f.id, "png"), m);
    }
    if (f.has_depth()) {
      core::ExrImage e(f.camera.width, f.camera.height);
      e.add("Z", f.depth);
      if (!f.confidence.empty()) e.add("confidence", f.confidence);
      core::write_exr(dir / "depth" / frame_file_name(f.id, "exr"), e);
    }
    poses.push_back({f.id, f.world_from_cam.matrix()});
  }
  core::write_poses_json(dir / "poses.json", poses);
  const auto& c = input.frames.at(0).camera;
  nlohmann::json intr = {{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy}};
  core::write_file_atomic(dir / "intrinsics.json", intr.dump(1));
}

}  // namespace host3r::recon::testing
