#pragma once
// The COLMAP peer: Debian's COLMAP (3.8, CPU build) run on the same frames as host3r, with
// unknown focal (one shared camera whose focal COLMAP estimates from its default prior) and the
// same masks, then its sparse model converted to the folder layout `host3r infer` writes
// (OUT/poses.json with "failed", OUT/intrinsics.json, OUT/points.ply,
// OUT/colmap/{cameras,images,points3D}.txt), so that `host3r eval run --est OUT` scores it with
// the same code.
// One run is one or more attempts (settings: camera model, matcher, masks, guided matching,
// mapper minimums); `--expert` runs expert_attempts() and keeps the reconstruction that
// registers the most frames. COLMAP's own files stay in OUT/work/ (features_<k>.db, matches_<k>.db,
// attempt_<i>/sparse/<m>/*.bin and model_txt_<m>/).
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

// One setting of the peer, as an expert would vary it on a turntable video.
struct ColmapAttempt {
  std::string camera_model = "SIMPLE_RADIAL";  // one shared camera, focal unknown
  std::string matcher = "exhaustive";          // exhaustive | sequential
  bool masks = true;                           // use the masks (when given)
  bool guided = false;                         // SiftMatching.guided_matching
  // Mapper minimums lowered for small hand-object regions: init_min_num_inliers 100 -> 30,
  // abs_pose_min_num_inliers 30 -> 12, abs_pose_min_inlier_ratio 0.25 -> 0.15,
  // min_num_matches 15 -> 10, init_min_tri_angle 16 -> 4 deg.
  bool relaxed_mapper = false;
  std::string label() const;  // e.g. "SIMPLE_PINHOLE exhaustive masks guided relaxed"
};

// The expert's attempts, most promising first: the camera models (SIMPLE_RADIAL, SIMPLE_PINHOLE,
// PINHOLE), guided matching, the relaxed mapper, sequential matching and the masks off. Without
// masks the attempts that differ only by masks are left out.
std::vector<ColmapAttempt> expert_attempts(bool have_masks);

struct ColmapPeerOptions {
  std::filesystem::path frames;                 // %010d.png (or any image names holding the frame number)
  std::optional<std::filesystem::path> masks;   // same names as frames, 0 = background
  std::filesystem::path out;
  std::string colmap = "colmap";                // executable (PATH lookup)
  // Attempts to run; the reconstruction that registers the most frames is kept (ties: the lowest
  // mean reprojection error). Empty = one attempt of the fields below.
  std::vector<ColmapAttempt> attempts;
  std::string camera_model = "SIMPLE_RADIAL";
  std::string matcher = "exhaustive";           // exhaustive | sequential
  int threads = 2;
  int max_image_size = 3200;                    // COLMAP's SiftExtraction.max_image_size
  // Start no further attempt after this many seconds (0 = no bound); the first always runs, and
  // attempts stop early once one registers every frame.
  double budget_s = 0;
  void check() const;
};

struct ColmapAttemptResult {
  ColmapAttempt attempt;
  int num_registered = 0;
  int num_models = 0;
  int64_t num_points = 0;
  double mean_reprojection_error_px = 0;  // over the best model's points (0 without a model)
  double seconds = 0;                      // this attempt's own steps (shared steps counted once)
};

struct ColmapPeerResult {
  int num_frames = 0;
  int num_registered = 0;
  int num_models = 0;
  std::vector<int64_t> failed;  // frame ids without a pose
  std::vector<ColmapAttemptResult> attempts;
  int chosen = -1;              // index into attempts of the kept reconstruction (-1: none registered)
  double seconds = 0;
};

// Runs the peer; writes OUT as described above plus OUT/colmap_peer.json (options, every
// attempt with its commands, exit codes, timings and counts, the chosen one, COLMAP's version
// line). Attempts with the same camera model and masks share one feature extraction, and those
// that also share the matcher and guided matching one matching. Throws InputError when the
// frames folder is missing or empty, a mask is missing, or the colmap executable cannot be run;
// a COLMAP step other than the mapper failing is an InputError naming its log.
ColmapPeerResult run_colmap_peer(const ColmapPeerOptions& options);

}  // namespace host3r::eval
