#pragma once
// The COLMAP peer: Debian's COLMAP (3.8, CPU build) run on the same frames as host3r, with
// unknown focal (one shared SIMPLE_RADIAL camera whose focal COLMAP estimates from its default
// prior) and the same masks, then its sparse model converted to the folder layout `host3r
// infer` writes (../prompts: OUT/poses.json with "failed", OUT/intrinsics.json, OUT/points.ply,
// OUT/colmap/{cameras,images,points3D}.txt), so that `host3r eval run --est OUT` scores it with
// the same code.
// COLMAP's own files stay in OUT/work/ (database.db, sparse/<k>/*.bin, model_txt_<k>/).
// Steps (each a `colmap` process, logs in OUT/logs/): feature_extractor (SIFT on the CPU,
// masks: 0 = ignore, COLMAP reads <mask_dir>/<image name>.png), exhaustive_matcher (or
// sequential_matcher), mapper, model_converter --output_type TXT on the model with the most
// registered images (the mapper may split the scene into several).
// Dense reconstruction is not run: COLMAP's patch_match_stereo needs CUDA, which the Debian
// build lacks; colmap_peer.json says so. A mapper that finds no model is a result, not an
// error: every frame is then listed as failed.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace host3r::eval {

struct ColmapPeerOptions {
  std::filesystem::path frames;                 // %010d.png (or any image names holding the frame number)
  std::optional<std::filesystem::path> masks;   // same names as frames, 0 = background
  std::filesystem::path out;
  std::string colmap = "colmap";                // executable (PATH lookup)
  std::string camera_model = "SIMPLE_RADIAL";
  std::string matcher = "exhaustive";           // exhaustive | sequential
  int threads = 2;
  int max_image_size = 3200;                    // COLMAP's SiftExtraction.max_image_size
  void check() const;
};

struct ColmapPeerResult {
  int num_frames = 0;
  int num_registered = 0;
  int num_models = 0;
  std::vector<int64_t> failed;  // frame ids without a pose
  double seconds = 0;
};

// Runs the peer; writes OUT as described above plus OUT/colmap_peer.json (options, commands,
// exit codes, timings, COLMAP's version line, counts). Throws InputError when the frames folder
// is missing or empty, a mask is missing, or the colmap executable cannot be run; a COLMAP
// step other than the mapper failing is an InputError naming its log.
ColmapPeerResult run_colmap_peer(const ColmapPeerOptions& options);

}  // namespace host3r::eval
