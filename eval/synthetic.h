#pragma once
// Reader for host3r's synthetic sequences (`host3r datagen sequence`, datagen/mv_sequence.h),
// so that they are evaluated as ground truth directly:
//   DIR/sequence.json        {"format": "host3r.mv_obman.sequence", ...}
//   DIR/poses.json           host3r.poses, world_from_cam per frame (world = object frame), metres
//   DIR/intrinsics.json      {"width", "height", "fx", "fy", "cx", "cy", "K"} (pixels)
//   DIR/rgb/%010d.png, DIR/mask/%010d.png, DIR/depth/%010d.exr (channel "Z", metres)
//   DIR/gt_mesh/ho/homesh.obj (hand + object, object frame, metres), gt_mesh/obj_mesh/objmesh.obj
// The folder also carries SHOWMe-style icp_res/%010d/f_trans.txt; poses.json is the source read
// here (the two agree; the datagen tests check it). Meshes are in metres: SHOWMe's mm rule is
// not applied.
//
// Also: the generic GT-sequence view the commands use, for a SHOWMe sequence or a synthetic one.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/io/pose_file.h"

namespace host3r::eval {

struct SequenceIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
};

enum class GtLayout { kShowme, kSynthetic };

struct GtSequence {
  std::string name;  // folder name
  std::filesystem::path dir;
  GtLayout layout = GtLayout::kShowme;
  SequenceIntrinsics intrinsics;
  std::vector<int64_t> rgb_frames;  // ids of rgb/%010d.png, increasing
  std::vector<core::FramePose> gt_poses;  // world_from_cam, increasing id
  std::filesystem::path ho_mesh_path;
  bool mesh_in_showme_units = true;  // apply showme_rescale_mesh() (SHOWMe only)
};

// True when DIR/sequence.json exists and names the format "host3r.mv_obman.sequence".
bool is_synthetic_sequence(const std::filesystem::path& dir);

// Reads a synthetic sequence folder. Throws InputError naming the file and key for a missing or
// malformed sequence.json / intrinsics.json / poses.json, or a poses.json without frames.
GtSequence read_synthetic_sequence(const std::filesystem::path& dir);

// A synthetic sequence, else a SHOWMe sequence folder (showme.h).
GtSequence read_gt_sequence(const std::filesystem::path& dir);

// Sequence folders of a root holding SHOWMe and/or synthetic sequences, sorted by name.
std::vector<std::string> list_gt_sequences(const std::filesystem::path& root);

// Resolves an estimate given as a poses JSON file or as a folder holding poses.json (the
// `host3r infer` output layout); nullopt for "-".
std::optional<std::filesystem::path> resolve_estimate_poses(const std::string& arg);
// Resolves a mesh given as a file or as a folder holding mesh.{ply,obj,glb} (the `host3r recon`
// output layout); nullopt for "-".
std::optional<std::filesystem::path> resolve_estimate_mesh(const std::string& arg);

}  // namespace host3r::eval
