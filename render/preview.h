#pragma once
// Preview renders of mesh files: the engine behind `host3r render`. Renders `views` cameras
// orbiting the meshes' bounding sphere (or one explicit camera per --camera) and writes, per
// view k (k = 000, 001, ...), into out_dir:
//   view_k_rgb.png      sRGB colour (8 bit)
//   view_k_mask.png     labels, 8-bit grey: mesh i (0-based, in the order given) has label i+1
//   view_k_depth.exr    float32 channel "Z", metres along the optical axis, 0 = no surface
//   view_k_depth.png    depth preview: near surfaces bright, background black
//   view_k_normals.png  camera-frame normals as (n + 1) / 2 (with `normals`)
//   view_k_points.exr   camera-frame XYZ pointmap, channels "X","Y","Z" (with `points`)
// plus cameras.json (per view: width, height, fx, fy, cx, cy, cam_from_world row-major 4x4,
// near, far) and render_options.json (the resolved options, mesh files, renderer string).
// All files are written atomically.
#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/triangle_mesh.h"
#include "core/util/fs.h"
#include "render/egl_context.h"

namespace host3r::render {

struct PreviewOptions {
  int width = 512;
  int height = 384;
  // Focal lengths and principal point (pixels); when unset: square pixels, centred principal
  // point, horizontal field of view fov_x_deg.
  std::optional<std::array<double, 4>> fx_fy_cx_cy;
  double fov_x_deg = 50.0;
  int views = 4;               // orbit positions, evenly spaced in azimuth
  double elevation_deg = 20.0; // above the plane orthogonal to `up`
  char up = 'y';               // world up axis of the mesh files: 'x', 'y' or 'z'
  double distance = 0.0;       // metres from the bounds centre; 0 = fit the bounding sphere
  int msaa = 4;
  Eigen::Vector3f background = Eigen::Vector3f::Zero();  // sRGB in [0, 1]
  bool normals = true;
  bool points = false;
  ContextOptions context;
  // Throws core::InputError naming the bad option.
  void check() const;
};

struct PreviewResult {
  int views = 0;
  std::vector<core::fs::path> files;  // every file written
  std::string renderer;               // EglContext::describe()
  double seconds = 0;                 // rendering and writing
};

// `names` label the meshes in render_options.json (e.g. their file paths); same length.
PreviewResult render_previews(const std::vector<core::TriangleMesh>& meshes, const std::vector<std::string>& names,
                              const PreviewOptions& options, const core::fs::path& out_dir);

}  // namespace host3r::render
