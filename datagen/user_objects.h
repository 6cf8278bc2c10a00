#pragma once
// User-supplied objects: single mesh files or folders (ShapeNet-style trees with
// models/model_normalized.obj, YCB-style trees, or any folder of meshes assimp reads),
// loaded with core::load_mesh and normalised like ObMan's objects: bounding box centred at
// the origin, scaled to a sampled diagonal. A file that cannot be used (unreadable, no
// faces, NaN vertices, zero extent, a named texture file missing, or no texture when one is
// required) is skipped with a warning naming it; nothing aborts the scan.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "core/util/rng.h"

namespace host3r::datagen {

struct UserObjectOptions {
  double min_diagonal = 0.10;  // m, sampled uniformly per object
  double max_diagonal = 0.30;
  bool require_texture = false;
};

// The mesh files under root, sorted (root itself when it is a file). In a folder that holds a
// "model_normalized.obj" (ShapeNet), only that file of the folder is taken. Other files that are
// not a mesh's companions (textures, materials, buffers, text) are passed over with a warning
// and, when `skipped` is given, a "path: reason" line each (e.g. a .blend file).
std::vector<std::filesystem::path> find_mesh_files(const std::filesystem::path& root,
                                                   std::vector<std::string>* skipped = nullptr);

// Loads and normalises one file to a diagonal drawn from rng; nullopt (and a logged warning
// with the path and the reason) when it cannot be used.
std::optional<core::TriangleMesh> load_user_object(const std::filesystem::path& path, core::Rng& rng,
                                                   const UserObjectOptions& options = {});

struct UserObjectScan {
  std::vector<core::TriangleMesh> objects;
  std::vector<std::string> skipped;  // "path: reason"
};
// Every usable object under root; object i draws its diagonal from core::Rng(seed, i).
// Throws InputError only when root does not exist.
UserObjectScan load_user_objects(const std::filesystem::path& root, uint64_t seed,
                                 const UserObjectOptions& options = {});

}  // namespace host3r::datagen
