#pragma once
// One reconstruction run, as `host3r recon` does it: read the input folder (recon_input.h),
// reconstruct with the chosen method, write the meshes and recon.json:
//   OUT/mesh.ply, OUT/mesh.obj, OUT/mesh.glb   (mesh_export.h)
//   OUT/poses.json   the refined world_from_cam per frame (eval/pose_file.h), when the poses
//                    were refined (--refine-poses depth and/or the neural method)
//   OUT/recon.json   {"format": "host3r.recon", "input", "method", "options" (resolved),
//                     "frames": [ids], "failed": [ids from poses.json], "mesh": {vertices, faces},
//                     "stats" (per method; neural: per-frame "frame_pose_change" in degrees
//                     and input units, per-iteration mean "pose_step_deg"), "pose_refinement" (with --refine-poses depth:
//                     options, scene radius, per-round gate / mean step / RMS, per frame the
//                     correction in degrees and input units, inlier fraction, diverged),
//                     "timings_s": {read, refine_poses, reconstruct, colorize, write, total},
//                     "peak_rss_bytes"}
#include <filesystem>
#include <string>

#include "core/geometry/triangle_mesh.h"
#include "recon/neural_sdf.h"
#include "recon/pose_refine.h"
#include "recon/tsdf.h"
#include "recon/visual_hull.h"

namespace host3r::recon {

enum class ReconMethod { kVisualHull, kTsdf, kNeural };

// "vh" | "tsdf" | "neural"; throws InputError naming the value otherwise.
ReconMethod parse_recon_method(const std::string& name);
std::string recon_method_name(ReconMethod method);

struct ReconRunOptions {
  std::filesystem::path input;
  std::filesystem::path out;
  ReconMethod method = ReconMethod::kTsdf;
  int max_frames = 0;  // > 0: this many frames, evenly spaced
  VisualHullOptions vh;
  TsdfOptions tsdf;
  // Neural: initialised from the TSDF when the input has depth, else from the visual hull
  // (init "auto"), computed at init_resolution.
  NeuralOptions neural;
  std::string neural_init = "auto";  // auto | tsdf | vh
  int init_resolution = 64;
  // Depth-based pose refinement before reconstructing (pose_refine.h): "none" | "depth".
  std::string refine_poses = "none";
  PoseRefineOptions refine;
  // > 0: INPUT/edges.json (a `host3r infer` output) as rotation priors with this weight.
  double pose_prior_weight = 0;
  bool progress = true;
};

struct ReconRunReport {
  core::TriangleMesh mesh;
  int frames = 0;
  double seconds = 0;
};

ReconRunReport run_recon(const ReconRunOptions& options);

// The field the neural method is pretrained to, as run_recon builds it: options.neural_init
// ("auto": the TSDF with depth, else the visual hull) at options.init_resolution, the other
// settings from options.tsdf / options.vh; the box it spans and the kind used ("tsdf" | "vh").
// Throws InputError for another neural_init.
struct NeuralInitField {
  VoxelGrid field;
  Box3d box;
  std::string kind;
};
NeuralInitField neural_init_field(const ReconInput& input, const ReconRunOptions& options);

}  // namespace host3r::recon
