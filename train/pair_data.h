#pragma once
// Training pairs from Multi-View ObMan shards (datagen/mv_shard.h): scene index, stratified
// pair sampler with a co-visibility test, augmentation with consistent intrinsics, and the
// background batch loader.
//
// Ground truth (shared/spec/datasets.md): per view X = K^-1 [u d, v d, d]^T from depth d
// (metres), then both views expressed in view 1's camera frame,
// X^{2,1} = cam1_from_world * world_from_cam2 * X^2. A pixel is valid when its depth is valid
// and its label is hand (1) or object (2) - the method trains on hand-object pixels only; the
// forearm occluder (3) and the background are excluded.
//
// Augmentation of a view to a target size tw x th: scale s >= max(tw / w, th / h) (drawn up to
// max_zoom times that), crop offset (x0, y0) in the scaled image. A target pixel (u, v) reads
// the source at ((u + x0 + 0.5) / s - 0.5, (v + y0 + 0.5) / s - 0.5): RGB bilinear, depth and
// labels from the nearest source pixel (whose exact back-projected point is the GT), and
// K' = [[s fx, 0, s (cx + 0.5) - 0.5 - x0], [0, s fy, s (cy + 0.5) - 0.5 - y0], [0, 0, 1]].
// Colour jitter (brightness, contrast, saturation, hue) applies to rendered (non-background)
// pixels only, so the background stays black as at inference.
//
// Determinism: the pair of item k at step s depends only on (seed, s, k) via core::Rng
// substreams, never on threads, prefetch depth or the number of processes.
#include <Eigen/Core>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <string_view>
#include <vector>

#include "core/geometry/camera.h"
#include "core/util/rng.h"
#include "datagen/mv_obman.h"
#include "nn/autograd/tensor.h"
#include "train/correspondences.h"
#include "train/train_config.h"

namespace host3r::datagen {
class MvShardReader;
}

namespace host3r::train {

class OnlineScenes;

// Labels of datagen/mv_obman.h counted as hand-object pixels.
inline bool hand_object_label(uint8_t label) { return label == 1 || label == 2; }

struct ViewMeta {
  core::PinholeCamera camera;
  Eigen::Matrix4d cam_from_world = Eigen::Matrix4d::Identity();
  double hand_visibility = 0, object_visibility = 0;
};
struct SceneMeta {
  int shard = 0;        // index into SceneIndex::shard_paths()
  int64_t local = 0;    // scene within the shard
  int64_t scene_id = 0; // the dataset's scene index
  int width = 0, height = 0;
  std::vector<ViewMeta> views;
};

// Every scene of the shards (*.h5) in a folder (or its shards/ subfolder), metadata only.
// Every HDF5 call of this module goes through one process-wide lock (Debian's HDF5 is not
// thread-safe), so indexes may be read from any thread. Errors name the shard file.
// A shard with the sidecar `shard_N.json` that `datagen generate` writes must have the size it
// records (a truncated or replaced shard is an error, not trained on); with verify_checksums
// every shard is also read whole and its content checksum compared (datagen's verify_mv_shard:
// about a second per 8 MB shard here).
class SceneIndex {
 public:
  explicit SceneIndex(const std::filesystem::path& dir, bool verify_checksums = false);
  ~SceneIndex();
  SceneIndex(const SceneIndex&) = delete;
  SceneIndex& operator=(const SceneIndex&) = delete;

  const std::vector<SceneMeta>& scenes() const { return scenes_; }
  const std::vector<std::filesystem::path>& shard_paths() const { return paths_; }
  int64_t num_views() const;
  // One view with images; throws core::InputError naming the shard, scene and view.
  datagen::MvView read_view(int64_t scene, int view) const;

 private:
  std::vector<std::filesystem::path> paths_;
  std::vector<std::unique_ptr<datagen::MvShardReader>> readers_;
  std::vector<SceneMeta> scenes_;
};

// A view brought to the network's input size.
struct AugmentedView {
  int width = 0, height = 0;
  core::PinholeCamera camera;       // intrinsics of the augmented image
  std::vector<float> rgb;           // 3 x H x W, [-1, 1] (network input layout)
  std::vector<float> points;        // H x W x 3, the view's own camera frame, metres
  std::vector<uint8_t> valid;       // H x W, 1 = hand-object pixel with valid depth
};
struct ColorJitter {
  double brightness = 1, contrast = 1, saturation = 1, hue = 0;  // factors; hue in turns
};
// The geometric part of the augmentation (formulas in the header comment). scale is s, the
// crop (x0, y0) is in the scaled image; the crop may not leave the scaled image.
AugmentedView augment_view(const datagen::MvView& view, int target_width, int target_height, double scale,
                           int x0, int y0, const ColorJitter& jitter = {});

// Share of a's hand-object pixels (every `stride`-th pixel on each axis) that land inside b's
// image in front of b with b's depth within `relative_tolerance` of the projected depth.
double covisibility(const datagen::MvView& a, const datagen::MvView& b, double relative_tolerance, int stride = 2);

// Relative rotation angle between two views, degrees.
double relative_rotation_deg(const ViewMeta& a, const ViewMeta& b);

// One training pair, ready for the network: both views' GT in view 1's camera frame.
struct PairSample {
  int width = 0, height = 0;
  std::vector<float> img1, img2;    // 3 x H x W
  std::vector<float> pts1, pts2;    // H x W x 3, view 1's frame
  std::vector<uint8_t> valid1, valid2;
  core::PinholeCamera camera1, camera2;
  Eigen::Matrix4d cam1_from_cam2 = Eigen::Matrix4d::Identity();
  int64_t scene = 0;  // SceneIndex position; -1 for a pair rendered on the fly
  int64_t online_scene = -1;  // the rendered scene's index (train/online_scenes.h), -1 for shard pairs
  int view1 = 0, view2 = 0;
  double covisibility = 0;
  // Sampled ground-truth correspondences (train/correspondences.h), training pairs of a model
  // with a matching head only.
  std::vector<Correspondence> matches;
  // The same pair in the other order (view 2 first).
  PairSample swapped() const;
};

// The checks of a rotation-bin weight list (data.rotation_bin_weights, run.val_rotation_bin_weights):
// empty, or one finite weight >= 0 per bin, not all 0; errors name `key`.
void check_rotation_bin_weights(const std::vector<double>& weights, int rotation_bins, std::string_view key);

class PairSampler {
 public:
  PairSampler(const SceneIndex& index, const DataOptions& options);
  const SceneIndex& index() const { return index_; }
  // Number of candidate pairs usable at resolution r (of options.resolutions).
  int64_t num_candidates(size_t r) const;
  size_t num_resolutions() const { return options_.resolutions.size(); }
  const DataOptions& options() const { return options_; }
  // A pair for resolution r. augment = false: the covering scale, centred crop, no jitter
  // (validation).
  PairSample draw(core::Rng& rng, size_t resolution, bool augment) const;
  // Builds a pair from two given views.
  PairSample make_pair(int64_t scene, int view1, int view2, size_t resolution, core::Rng* augment_rng) const;
  // data.online_share > 0 only: the renderer of fresh scenes (nullptr otherwise).
  const OnlineScenes* online() const { return online_.get(); }
  // A pair for resolution r from scenes rendered on the fly, first_scene, first_scene + 1, ...
  // (OnlineScenes::first_scene): a scene whose aspect does not fit r is skipped; the rotation
  // bin is drawn first by data.rotation_bin_weights (when given), then a (rotation, occlusion)
  // cell among the scene's non-empty ones and the cell's view pairs in random order until one
  // passes data.min_covisibility; a scene without such a pair is followed by the next, up to
  // data.max_pair_draws scenes, after which the best pair seen is taken (the bin dropped when
  // no scene had a pair in it).
  PairSample draw_online(core::Rng& rng, size_t resolution, uint64_t first_scene) const;

 private:
  struct Candidate {
    int32_t scene;
    uint8_t a, b;
  };
  struct Stratum {
    std::vector<std::vector<uint32_t>> cells;  // candidate ids per (rotation, occlusion) cell
    std::vector<int> nonempty;
    // data.rotation_bin_weights only: the non-empty cells of each rotation bin and the running
    // sum of the weights of the bins that have any.
    std::vector<std::vector<int>> bin_cells;
    std::vector<double> bin_cdf;
  };
  const SceneIndex& index_;
  DataOptions options_;
  std::shared_ptr<const OnlineScenes> online_;
  std::vector<double> online_bin_cdf_;  // running sums of data.rotation_bin_weights (draw_online)
  std::vector<Candidate> candidates_;
  std::vector<Stratum> strata_;  // per resolution
};

// A micro-batch as network tensors.
struct Batch {
  int64_t step = 0;
  int micro = 0;
  nn::Tensor img1, img2;      // [B, 3, H, W]
  nn::Tensor gt1, gt2;        // [B, H, W, 3]
  nn::Tensor mask1, mask2;    // [B, H, W], 1 = valid
  std::vector<PairSample> samples;  // with images (for validation metrics); empty in training batches
  std::vector<std::vector<Correspondence>> matches;  // per item (empty without a matching head)
};
Batch collate(const std::vector<PairSample>& items, bool keep_samples);

// Items of micro-batch `micro` of step `step` for process `rank` of `world`: with
// symmetrisation, items/2 pairs each in both orders. Global pair g = (micro * world + rank) *
// pairs + k draws from Rng(seed, 1).substream(step).substream(1 + g); the resolution from
// substream(0), shared by every process and micro-batch of the step. with_matches: each pair
// also samples data.matches_per_pair ground-truth correspondences (after its augmentation
// draws, from the same stream).
std::vector<PairSample> draw_items(const PairSampler& sampler, uint64_t seed, int64_t step, int micro, int rank,
                                   int world, int items, bool symmetrize, bool with_matches = false);

// Fixed held-out pairs (no augmentation), `pairs` of them, cycling through the resolutions.
std::vector<PairSample> draw_validation_pairs(const PairSampler& sampler, uint64_t seed, int pairs);

// Background loader: produces the micro-batches (step, micro) in order from first_step on,
// at most `depth` ahead. Exceptions of the worker are rethrown by next().
class BatchLoader {
 public:
  BatchLoader(const PairSampler& sampler, uint64_t seed, int64_t first_step, int accumulation, int rank, int world,
              int items, bool symmetrize, int depth, bool with_matches = false);
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;
  Batch next();

 private:
  void run();
  const PairSampler& sampler_;
  uint64_t seed_;
  int64_t step_;
  int accumulation_, rank_, world_, items_;
  bool symmetrize_;
  bool with_matches_;
  size_t depth_;
  std::deque<Batch> queue_;
  std::exception_ptr error_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace host3r::train
