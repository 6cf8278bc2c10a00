#pragma once
// The one triangle-mesh type shared by loaders, the renderer, the data generator and the
// reconstruction stage. Plain data: per-vertex arrays are either empty or have one entry per
// vertex. Units metres. Faces are counter-clockwise seen from outside (outward normals).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace host3r::core {

// An RGB8 texture image, row-major, row 0 at the top; uv (0,0) is the bottom-left corner
// (OpenGL / OBJ convention), so texel row = (1 - v) * height.
struct TextureImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3
  bool empty() const { return width == 0 || height == 0; }
};

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> faces;
  std::vector<Eigen::Vector3f> normals;  // optional, unit length
  std::vector<Eigen::Vector2f> uvs;      // optional
  std::vector<Eigen::Vector3f> colors;   // optional, linear RGB in [0, 1]
  TextureImage texture;                  // optional, used with uvs
  std::string name;                      // where it came from (file, generator), for messages

  size_t num_vertices() const { return vertices.size(); }
  size_t num_faces() const { return faces.size(); }
};

// Axis-aligned bounds of the vertices; min > max componentwise when the mesh is empty.
struct Aabb3f {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f max = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
  bool valid() const { return (min.array() <= max.array()).all(); }
  Eigen::Vector3f center() const { return 0.5f * (min + max); }
  Eigen::Vector3f extent() const { return max - min; }
};

inline Aabb3f bounds(const TriangleMesh& mesh) {
  Aabb3f box;
  for (const auto& v : mesh.vertices) {
    box.min = box.min.cwiseMin(v);
    box.max = box.max.cwiseMax(v);
  }
  return box;
}

// Area-weighted vertex normals from the faces (overwrites mesh.normals).
inline void compute_vertex_normals(TriangleMesh& mesh) {
  mesh.normals.assign(mesh.vertices.size(), Eigen::Vector3f::Zero());
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3f n =
        (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    for (int k = 0; k < 3; ++k) mesh.normals[f[k]] += n;
  }
  for (auto& n : mesh.normals) {
    const float len = n.norm();
    n = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
  }
}

}  // namespace host3r::core
