#pragma once
// Reader of a sequence / inference folder (the layout of ../shared: prompts/interfaces.md,
// written by `host3r datagen sequence` and `host3r infer`):
//   DIR/poses.json        host3r.poses, world_from_cam per frame (eval/pose_file.h); frames
//                         absent from it (failed frames) are not reconstructed
//   DIR/intrinsics.json   {"width","height","fx","fy","cx","cy"[,"K"]} plus optional
//                         "frames": {"<id>": {"fx","fy","cx","cy"}} per-frame overrides
//   DIR/rgb/%010d.png     frames (required)
//   DIR/mask/%010d.png    255 = hand or object (optional as a folder; when the folder exists
//                         every frame's mask must exist)
//   DIR/depth/%010d.exr   channel "Z" (units of poses.json, 0 = none), optional "confidence"
//                         (optional as a folder, like mask/)
// Images must have the size in intrinsics.json. Problems throw core::InputError naming the file
// (and key) and what was expected.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/image.h"

namespace host3r::recon {

struct ReconFrame {
  int64_t id = 0;
  core::PinholeCamera camera;
  core::Rigid3d world_from_cam;
  core::ImageU8 rgb;             // 3 channels
  std::vector<uint8_t> mask;     // width * height, 1 = foreground; empty when no mask/
  std::vector<float> depth;      // width * height, 0 = invalid; empty when no depth/
  std::vector<float> confidence; // width * height; empty when absent
  bool has_mask() const { return !mask.empty(); }
  bool has_depth() const { return !depth.empty(); }
};

struct ReconInput {
  std::filesystem::path dir;
  std::vector<ReconFrame> frames;  // sorted by id
  std::vector<int64_t> failed;     // ids listed under "failed" in poses.json
  bool has_masks() const { return !frames.empty() && frames[0].has_mask(); }
  bool has_depth() const { return !frames.empty() && frames[0].has_depth(); }
};

struct ReadInputOptions {
  bool read_depth = true;  // skip depth/ (e.g. for the visual hull)
  int max_frames = 0;      // > 0: keep this many frames, evenly spaced over the sequence
};

ReconInput read_recon_input(const std::filesystem::path& dir, const ReadInputOptions& options = {});

// Frame file name "%010d.<ext>".
std::string frame_file_name(int64_t id, const std::string& ext);

}  // namespace host3r::recon
