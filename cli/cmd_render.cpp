#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <sstream>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "render/preview.h"

namespace host3r::cli {
namespace {

std::vector<double> parse_numbers(const std::string& text, size_t count, const char* option) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      core::throw_input_error("{} '{}': '{}' is not a number", option, text, item);
    }
  }
  if (values.size() != count) core::throw_input_error("{} '{}': {} values, expected {}", option, text, values.size(), count);
  return values;
}

}  // namespace

int cmd_render(int argc, char** argv) {
  CLI::App app{command_description("render"), argv[0]};
  std::vector<std::string> mesh_files;
  std::string out_dir, camera, size, background, platforms = "auto";
  render::PreviewOptions options;
  std::string up = "y";
  app.add_option("--mesh", mesh_files, "Mesh file (any format assimp reads); repeat for more, labels 1, 2, ...")->required();
  app.add_option("--out", out_dir, "Output folder")->required();
  app.add_option("--size", size, "Image size WxH (default 512x384)");
  app.add_option("--camera", camera, "Intrinsics fx,fy,cx,cy in pixels (default: --fov, centred)");
  app.add_option("--fov", options.fov_x_deg, "Horizontal field of view in degrees when --camera is not given")->capture_default_str();
  app.add_option("--views", options.views, "Number of orbit views")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--elevation", options.elevation_deg, "Orbit elevation in degrees")->capture_default_str();
  app.add_option("--up", up, "World up axis of the mesh files: x, y or z")->capture_default_str();
  app.add_option("--distance", options.distance, "Camera distance in metres (0 = fit the bounds)")->capture_default_str();
  app.add_option("--msaa", options.msaa, "Colour anti-aliasing samples")->capture_default_str();
  app.add_option("--background", background, "Background colour r,g,b in [0,1] (default black)");
  app.add_flag("--points", options.points, "Also write camera-frame XYZ pointmaps (EXR)");
  app.add_option("--egl-platform", platforms, "EGL platforms to try: auto, surfaceless, device (comma list)")->capture_default_str();
  HOST3R_PARSE(app, argc, argv);

  if (!size.empty()) {
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(size.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x') {
      core::throw_input_error("--size '{}': expected WxH, e.g. 512x384", size);
    }
    options.width = w;
    options.height = h;
  }
  if (!camera.empty()) {
    const auto v = parse_numbers(camera, 4, "--camera");
    options.fx_fy_cx_cy = std::array<double, 4>{v[0], v[1], v[2], v[3]};
  }
  if (!background.empty()) {
    const auto v = parse_numbers(background, 3, "--background");
    options.background = Eigen::Vector3f(float(v[0]), float(v[1]), float(v[2]));
  }
  if (up.size() != 1) core::throw_input_error("--up '{}': expected x, y or z", up);
  options.up = up[0];
  options.context.platforms = render::parse_egl_platforms(platforms);
  options.check();

  std::vector<core::TriangleMesh> meshes;
  for (const auto& file : mesh_files) meshes.push_back(core::load_mesh(file));
  const auto result = render::render_previews(meshes, mesh_files, options, out_dir);
  fmt::print("{} views, {} files in {} ({:.2f} s; {})\n", result.views, result.files.size(), out_dir, result.seconds,
             result.renderer);
  return 0;
}

}  // namespace host3r::cli
