#pragma once
// Reader for the SHOWMe dataset layout (../shared/spec/evaluation.md, "Dataset layouts"):
//   <root>/<seq_id>/rgb/%010d.png                 RGB frames, 1280x720
//   <root>/<seq_id>/icp_res/%010d/f_trans.txt      4x4 text per frame: obj_from_cam, i.e. the
//                                                  projection is K * inv(f_trans)[:3] * X
//   <root>/<seq_id>/gt_mesh/ho/homesh.obj          textured hand+object scan (some in mm)
//   <root>/<seq_id>/gt_mesh/obj_mesh/objmesh.obj   object only
//   <root>/<seq_id>/registration.json              {"object_pose": 4x4}
//   <root>/<seq_id>/depth/%010d.xyz.npz            optional, key arr_0, HxWx3 XYZ
// Pose files may be fewer than RGB frames; the frames with a pose are the GT frames (N).
// Meshes are loaded by core/io (not here); apply showme_mesh_scale() to what it returns.
#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "core/io/pose_file.h"

namespace host3r::eval {

struct ShowmeIntrinsics {
  double fx = 899.783, fy = 900.019, cx = 653.768, cy = 362.143;
  int width = 1280, height = 720;
  Eigen::Matrix3d k() const;
};

struct ShowmeSequence {
  std::string id;
  std::filesystem::path dir;
  ShowmeIntrinsics intrinsics;
  std::vector<int64_t> rgb_frames;  // ids of rgb/%010d.png, increasing
  std::vector<core::FramePose> gt_poses;  // world_from_cam = f_trans (camera pose in the scan frame), by id
  std::optional<Eigen::Matrix4d> object_pose;  // registration.json, when present
  std::filesystem::path ho_mesh_path() const { return dir / "gt_mesh" / "ho" / "homesh.obj"; }
  std::filesystem::path object_mesh_path() const { return dir / "gt_mesh" / "obj_mesh" / "objmesh.obj"; }
  std::filesystem::path rgb_path(int64_t frame) const;
  std::filesystem::path depth_path(int64_t frame) const;  // may not exist
  std::filesystem::path pose_path(int64_t frame) const;
};

// Sequence folders of a SHOWMe root (those with an icp_res/ or rgb/ folder), sorted by name.
std::vector<std::string> list_showme_sequences(const std::filesystem::path& root);

// Reads file lists, poses and registration of one sequence folder. Throws InputError naming
// the file for unreadable or malformed pose/registration files, or when the folder has
// neither rgb/ nor icp_res/.
ShowmeSequence read_showme_sequence(const std::filesystem::path& dir);

// A 4x4 matrix written as 16 whitespace-separated numbers (numpy.savetxt), checked rigid.
Eigen::Matrix4d read_matrix4_text(const std::filesystem::path& path);

// The GT-mesh unit rule: 1/1000 when the largest axis-aligned extent exceeds 1 (the mesh is
// in millimetres), else 1. showme_rescale_mesh() applies it and returns the factor used.
double showme_mesh_scale(const core::TriangleMesh& mesh);
double showme_rescale_mesh(core::TriangleMesh& mesh);

}  // namespace host3r::eval
