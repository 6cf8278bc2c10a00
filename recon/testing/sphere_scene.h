#pragma once
// An exactly known scene for the reconstruction tests: a sphere seen by a ring of cameras,
// with masks, depth and colours computed by ray casting (no renderer needed).
#include "core/geometry/triangle_mesh.h"
#include "recon/recon_input.h"

namespace host3r::recon::testing {

struct SphereScene {
  Eigen::Vector3d centre = Eigen::Vector3d(0.01, -0.005, 0.02);
  double radius = 0.05;
  int frames = 12;
  int width = 128, height = 96;
  double focal = 120.0;
  double distance = 0.35;
  double elevation_deg = 20.0;  // alternating +- per frame
};

// world_from_cam of frame k looking at the sphere's centre.
core::Rigid3d sphere_scene_pose(const SphereScene& scene, int k);

// Frames with rgb (0.5 + 0.5 n), mask and depth; ids 0..frames-1.
ReconInput make_sphere_input(const SphereScene& scene);

// The sphere as an icosphere (render::make_icosphere, 4 subdivisions, 5120 faces).
core::TriangleMesh sphere_mesh(const SphereScene& scene);

// A hand-object-like shape without symmetry for pose tests: the scene's sphere (the object)
// grasped by five capsules (four fingers and a thumb) with a box (the palm) below it, closed
// meshes in one (they interpenetrate; the z-buffer sees the union).
core::TriangleMesh lumpy_mesh(const SphereScene& scene);

// The ring of cameras of `scene` looking at `mesh`: depth from recon::render_depth (z-buffer),
// mask = covered pixels, rgb = 0.5 + 0.5 n of the depth image's normals.
ReconInput make_mesh_input(const core::TriangleMesh& mesh, const SphereScene& scene);

// Every frame's camera orbited about `centre` by `deg` degrees about a random axis (the object
// appears turned, as with a wrong pose estimate) and shifted by `trans` in a random direction
// (object_centred); or rotated and shifted about its own centre (camera-centred).
void perturb_poses(ReconInput& input, const Eigen::Vector3d& centre, double deg, double trans, uint64_t seed,
                   bool object_centred = true);

// Mean over frame pairs of the relative-rotation error of `est` against `gt`'s poses (gauge
// free), degrees.
double mean_pair_rotation_error_deg(const std::vector<core::Rigid3d>& est, const ReconInput& gt);

// The frames' world_from_cam.
std::vector<core::Rigid3d> poses_of(const ReconInput& input);

// Writes the input in the folder layout of recon_input.h (rgb/, mask/, depth/, poses.json,
// intrinsics.json).
void write_input_folder(const ReconInput& input, const std::filesystem::path& dir);

}  // namespace host3r::recon::testing
