#pragma once
// Exact closest-point and signed-distance queries on a triangle mesh, with a bounding-volume
// hierarchy (median split, 4 triangles per leaf, nearest-child-first traversal).
// Sign: angle-weighted pseudo-normals at the closest feature (face, edge or vertex;
// Baerentzen & Aanaes, IEEE TVCG 2005), exact for closed, consistently oriented meshes.
// Vertices are welded by position first, so UV seams do not matter. For unions of
// overlapping closed parts (a mug's handle sunk into its wall) the sign can be wrong only
// inside the overlap, i.e. deep inside the object.
#include <Eigen/Core>

#include <array>
#include <limits>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace host3r::datagen {

class MeshSdf {
 public:
  explicit MeshSdf(const core::TriangleMesh& mesh);

  struct Result {
    double distance = std::numeric_limits<double>::infinity();  // signed, < 0 inside (m)
    Eigen::Vector3d point = Eigen::Vector3d::Zero();   // closest surface point
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // outward unit normal of the surface there
    int face = -1;                                     // -1: nothing within max_distance
    bool found() const { return face >= 0; }
  };

  // Closest point within max_distance (unbounded by default). When nothing lies that close,
  // found() is false and distance = +max_distance: the caller knows only |d| >= max_distance.
  Result query(const Eigen::Vector3d& p,
               double max_distance = std::numeric_limits<double>::infinity()) const;
  double signed_distance(const Eigen::Vector3d& p) const { return query(p).distance; }

  const Eigen::Vector3d& lower() const { return lower_; }
  const Eigen::Vector3d& upper() const { return upper_; }
  size_t num_faces() const { return faces_.size(); }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1;  // children (internal) or -1
    int first = 0, count = 0;   // triangle range in order_ (leaf)
  };
  int build(int first, int count, std::vector<Eigen::Vector3d>& centroids);

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Eigen::Vector3i> faces_;
  std::vector<Eigen::Vector3d> face_normals_;
  std::vector<Eigen::Vector3d> vertex_normals_;           // angle-weighted
  std::vector<std::array<Eigen::Vector3d, 3>> edge_normals_;  // per face, edge k = (v_k, v_k+1)
  std::vector<int> order_;
  std::vector<Node> nodes_;
  Eigen::Vector3d lower_, upper_;
};

}  // namespace host3r::datagen
