#include "datagen/user_objects.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cctype>

#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/log.h"
#include "datagen/mesh_checks.h"

namespace host3r::datagen {

namespace fs = std::filesystem;

namespace {

constexpr std::array<std::string_view, 9> kMeshExt = {".obj", ".ply", ".stl", ".off", ".glb",
                                                      ".gltf", ".fbx", ".dae", ".3ds"};
// What sits beside meshes and is read through them (or is documentation): passed over silently.
constexpr std::array<std::string_view, 16> kCompanionExt = {".mtl", ".png", ".jpg", ".jpeg", ".bmp", ".tga",
                                                           ".tif", ".tiff", ".exr", ".hdr", ".bin", ".txt",
                                                           ".json", ".md", ".csv", ".yaml"};

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool is_mesh_file(const fs::path& p) {
  const std::string ext = lower_extension(p);
  return std::find(kMeshExt.begin(), kMeshExt.end(), ext) != kMeshExt.end();
}

bool is_companion_file(const fs::path& p) {
  const std::string ext = lower_extension(p);
  return std::find(kCompanionExt.begin(), kCompanionExt.end(), ext) != kCompanionExt.end();
}

// "path: reason", with the reason stripped of a leading copy of the path.
std::string skip_reason(const fs::path& path, const std::string& what) {
  const std::string p = path.string();
  std::string reason = what.starts_with(p + ": ") ? what.substr(p.size() + 2) : what;
  return p + ": " + reason;
}

std::optional<core::TriangleMesh> load_or_skip(const fs::path& path, core::Rng& rng, const UserObjectOptions& o,
                                               std::string* skipped) {
  try {
    core::TriangleMesh mesh = core::load_mesh(path);
    mesh.name = path.string();
    if (o.require_texture && mesh.texture.empty())
      core::throw_input_error("{}: has no texture (a texture is required)", path.string());
    normalize_to_diagonal(mesh, rng.uniform(o.min_diagonal, o.max_diagonal));
    core::compute_vertex_normals(mesh);
    return mesh;
  } catch (const core::InputError& e) {
    const std::string line = skip_reason(path, e.what());
    HOST3R_LOG_WARN("skipping object {}", line);
    if (skipped) *skipped = line;
    return std::nullopt;
  }
}

}  // namespace

std::vector<fs::path> find_mesh_files(const fs::path& root, std::vector<std::string>* skipped) {
  core::require_exists(root, "object path");
  if (!fs::is_directory(root)) return {root};
  std::vector<fs::path> files, shapenet_dirs, unread;
  for (const auto& entry : fs::recursive_directory_iterator(root, fs::directory_options::skip_permission_denied)) {
    if (!entry.is_regular_file()) continue;
    if (!is_mesh_file(entry.path())) {
      if (!is_companion_file(entry.path())) unread.push_back(entry.path());
      continue;
    }
    files.push_back(entry.path());
    if (entry.path().filename() == "model_normalized.obj") shapenet_dirs.push_back(entry.path().parent_path());
  }
  std::erase_if(files, [&](const fs::path& f) {
    return f.filename() != "model_normalized.obj" &&
           std::find(shapenet_dirs.begin(), shapenet_dirs.end(), f.parent_path()) != shapenet_dirs.end();
  });
  std::sort(files.begin(), files.end());
  std::sort(unread.begin(), unread.end());
  for (const fs::path& f : unread) {
    const std::string ext = lower_extension(f);
    const std::string line = fmt::format("{}: '{}' is not one of the mesh formats read ({}); convert it to one of them",
                                         f.string(), ext.empty() ? "(no extension)" : ext, fmt::join(kMeshExt, " "));
    HOST3R_LOG_WARN("skipping object {}", line);
    if (skipped) skipped->push_back(line);
  }
  return files;
}

std::optional<core::TriangleMesh> load_user_object(const fs::path& path, core::Rng& rng,
                                                   const UserObjectOptions& options) {
  return load_or_skip(path, rng, options, nullptr);
}

UserObjectScan load_user_objects(const fs::path& root, uint64_t seed, const UserObjectOptions& options) {
  UserObjectScan scan;
  const auto files = find_mesh_files(root, &scan.skipped);
  for (size_t i = 0; i < files.size(); ++i) {
    core::Rng rng(seed, i);
    std::string skipped;
    auto mesh = load_or_skip(files[i], rng, options, &skipped);
    if (mesh) scan.objects.push_back(std::move(*mesh));
    else scan.skipped.push_back(skipped);
  }
  HOST3R_LOG_INFO("{}: {} objects loaded, {} skipped", root.string(), scan.objects.size(), scan.skipped.size());
  return scan;
}

}  // namespace host3r::datagen
