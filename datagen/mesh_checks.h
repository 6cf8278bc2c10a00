#pragma once
// Topology and validity checks on core::TriangleMesh, for the object generator, user meshes
// and the signed-distance query.
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace host3r::datagen {

// Faces re-indexed onto one vertex per distinct position (UV seams duplicate vertices; the
// surface is still closed). remap[i] is the welded index of vertex i.
struct WeldedMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> faces;
  std::vector<int> remap;
};
WeldedMesh weld_by_position(const core::TriangleMesh& mesh);

struct ClosedMeshReport {
  size_t edges = 0;
  size_t boundary_edges = 0;      // used by one face
  size_t nonmanifold_edges = 0;   // used by three or more faces
  size_t misoriented_edges = 0;   // two faces traverse it in the same direction
  size_t degenerate_faces = 0;    // repeated corner after welding
  double volume = 0.0;            // signed, divergence theorem (m^3): > 0 = outward normals
  double area = 0.0;
  // Watertight and consistently oriented: every edge shared by exactly two faces in opposite
  // directions, no degenerate face.
  bool closed() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && degenerate_faces == 0;
  }
};
// Checks after welding coincident vertices.
ClosedMeshReport analyze_closed_mesh(const core::TriangleMesh& mesh);

// Centres the bounding box at the origin and scales so that its diagonal is `diagonal` m.
// Validates first (core::validate_mesh: InputError naming mesh.name for no faces, bad
// indices, non-finite vertices, zero extent, wrongly sized arrays).
void normalize_to_diagonal(core::TriangleMesh& mesh, double diagonal);

}  // namespace host3r::datagen
