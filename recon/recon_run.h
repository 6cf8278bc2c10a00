#pragma once
// One reconstruction run, as `host3r recon` does it: read the input folder (recon_input.h),
// reconstruct with the chosen method, write the meshes and recon.json:
//   OUT/mesh.ply, OUT/mesh.obj, OUT/mesh.glb   (mesh_export.h)
//   OUT/poses.json   neural only: the refined world_from_cam per frame (eval/pose_file.h)
//   OUT/recon.json   {"format": "host3r.recon", "input", "method", "options" (resolved),
//                     "frames": [ids], "failed": [ids from poses.json], "mesh": {vertices, faces},
//                     "stats" (per method), "timings_s": {read, reconstruct, colorize, write,
//                     total}, "peak_rss_bytes"}
#include <filesystem>
#include <string>

#include "core/geometry/triangle_mesh.h"
#include "recon/neural_sdf.h"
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
  bool progress = true;
};

struct ReconRunReport {
  core::TriangleMesh mesh;
  int frames = 0;
  double seconds = 0;
};

ReconRunReport run_recon(const ReconRunOptions& options);

}  // namespace host3r::recon
