#pragma once
// The poses file the evaluator reads (and host3r writes): JSON, units metres.
//
//   {
//     "format": "host3r.poses",            // optional; if present must be "host3r.poses"
//     "convention": "opencv",              // optional; only "opencv" (x right, y down, z forward)
//     "frames": [
//       {"id": 12, "world_from_cam": [[r00, r01, r02, tx], [..], [..], [0, 0, 0, 1]]},
//       {"id": "0000000013", "cam_from_obj": [16 numbers, row-major]},
//       ...
//     ]
//   }
//
// - id: the frame number, an integer or a string of decimal digits (SHOWMe "%010d" names,
//   HO3D "%04d"); frames of GT and estimate are matched by this number. Ids are unique.
// - Exactly one of "world_from_cam" (the camera pose in the hand-object frame, i.e. the
//   protocol's T) or "cam_from_obj" (= cam_from_world, the inverse) per frame, as a 4x4
//   row-major matrix given either as 4 rows of 4 numbers or as 16 numbers. The last row must
//   be 0 0 0 1 and the rotation block orthonormal with det > 0 (tolerance 1e-3, as
//   core::rigid3_nearest_from_matrix checks); the rotation is then re-orthonormalised (nearest
//   rotation, by SVD).
// Frames may be listed in any order; a method's output simply omits frames it failed on.
#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace host3r::core {

struct FramePose {
  int64_t id = 0;
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();  // camera pose in the object frame
};

// Reads a poses JSON file; throws core::InputError naming the file, the frame index and the key.
std::vector<FramePose> read_poses_json(const std::filesystem::path& path);
// Parses poses JSON text; `source` names it in errors.
std::vector<FramePose> parse_poses_json(const std::string& text, const std::string& source);
// Writes world_from_cam poses (4 rows of 4), atomically.
void write_poses_json(const std::filesystem::path& path, const std::vector<FramePose>& poses);

// Parses a frame id: a JSON-like integer text or digits with leading zeros ("0000000042" -> 42).
// Throws InputError with `what` if it is not a non-negative decimal integer.
int64_t parse_frame_id(const std::string& text, const std::string& what);

}  // namespace host3r::core
