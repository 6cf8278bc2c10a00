#include "recon/mesh_export.h"

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::recon {
namespace {

float srgb_to_linear(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

void append(std::vector<uint8_t>& buf, const void* data, size_t bytes) {
  const auto* p = static_cast<const uint8_t*>(data);
  buf.insert(buf.end(), p, p + bytes);
}

void append_u32(std::vector<uint8_t>& buf, uint32_t v) { append(buf, &v, 4); }

}  // namespace

void write_glb(const std::filesystem::path& path, const core::TriangleMesh& mesh) {
  HOST3R_CHECK(!mesh.vertices.empty() && !mesh.faces.empty());
  using nlohmann::json;
  std::vector<uint8_t> bin;
  json views = json::array(), accessors = json::array(), attributes = json::object();
  const uint32_t nv = static_cast<uint32_t>(mesh.vertices.size());
  auto add_vec3 = [&](const std::vector<Eigen::Vector3f>& data, const char* name, bool minmax, bool linearise) {
    const size_t offset = bin.size();
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const auto& v : data) {
      Eigen::Vector3f w = v;
      if (linearise)
        for (int k = 0; k < 3; ++k) w[k] = srgb_to_linear(w[k]);
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
      append(bin, w.data(), 12);
    }
    views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", data.size() * 12}, {"target", 34962}});
    json acc = {{"bufferView", views.size() - 1}, {"componentType", 5126}, {"count", nv}, {"type", "VEC3"}};
    if (minmax) {
      acc["min"] = {lo.x(), lo.y(), lo.z()};
      acc["max"] = {hi.x(), hi.y(), hi.z()};
    }
    accessors.push_back(acc);
    attributes[name] = accessors.size() - 1;
  };
  add_vec3(mesh.vertices, "POSITION", true, false);
  if (mesh.normals.size() == nv) add_vec3(mesh.normals, "NORMAL", false, false);
  if (mesh.colors.size() == nv) add_vec3(mesh.colors, "COLOR_0", false, true);
  const size_t index_offset = bin.size();
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) append_u32(bin, static_cast<uint32_t>(f[k]));
  views.push_back({{"buffer", 0}, {"byteOffset", index_offset}, {"byteLength", mesh.faces.size() * 12}, {"target", 34963}});
  accessors.push_back({{"bufferView", views.size() - 1}, {"componentType", 5125}, {"count", mesh.faces.size() * 3},
                       {"type", "SCALAR"}});
  const size_t index_accessor = accessors.size() - 1;
  while (bin.size() % 4) bin.push_back(0);
  json root = {
      {"asset", {{"version", "2.0"}, {"generator", "host3r recon"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}, {"name", mesh.name.empty() ? "reconstruction" : mesh.name}}}},
      {"meshes", {{{"primitives", {{{"attributes", attributes}, {"indices", index_accessor}, {"mode", 4}}}}}}},
      {"buffers", {{{"byteLength", bin.size()}}}},
      {"bufferViews", views},
      {"accessors", accessors},
  };
  std::string text = root.dump();
  while (text.size() % 4) text.push_back(' ');
  std::vector<uint8_t> out;
  append_u32(out, 0x46546C67u);  // "glTF"
  append_u32(out, 2);
  append_u32(out, static_cast<uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
  append_u32(out, static_cast<uint32_t>(text.size()));
  append_u32(out, 0x4E4F534Au);  // "JSON"
  append(out, text.data(), text.size());
  append_u32(out, static_cast<uint32_t>(bin.size()));
  append_u32(out, 0x004E4942u);  // "BIN\0"
  append(out, bin.data(), bin.size());
  core::write_file_atomic(path, std::span<const uint8_t>(out));
}

void write_recon_meshes(const std::filesystem::path& dir, const core::TriangleMesh& mesh, const std::string& stem) {
  core::ensure_directory(dir);
  core::save_mesh(dir / (stem + ".ply"), mesh);
  core::save_mesh(dir / (stem + ".obj"), mesh);
  write_glb(dir / (stem + ".glb"), mesh);
}

}  // namespace host3r::recon
