#pragma once
// Options of `host3r train` (configs/train/*.yaml, core/io/config.h rules: unknown keys are
// errors, every run saves its resolved copy as RUN_DIR/train_config.yaml). Keys are part of
// the checkpoint format: trainer_state.json stores the resolved config, so new keys must get
// defaults that reproduce the old behaviour.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace host3r::train {

// Pair sampling and augmentation (spec: shared/spec/datasets.md, pointmap-network.md "Loss").
struct DataOptions {
  // Training input sizes (width, height); each step draws one of them. A scene is used for a
  // size when its aspect allows (landscape sizes take scenes with width >= height, portrait
  // sizes height >= width).
  std::vector<std::array<int, 2>> resolutions = {{128, 96}, {96, 128}};
  // Crop rule (nn::CropMode). "full": a random rescale in [1, max_zoom] times the smallest scale that covers
  // the crop, then a random crop position (the principal point moves with it). "hand-object":
  // the crop is centred on the principal point (kept at the image centre, the inference
  // convention) and zoomed until the hand-object pixels fill it up to `crop_margin` on the
  // tighter side; the zoom is then drawn down by up to max_zoom (never below covering the
  // crop), so the model also sees the looser crops of a whole video's mask union.
  std::string crop = "full";
  double crop_margin = 0.05;  // fraction of the half-size left free around the hand-object
  double max_zoom = 1.3;
  // Minimum co-visibility of a pair: min over both directions of the share of a view's
  // hand-object pixels seen by the other view (projection inside, depth within tolerance).
  double min_covisibility = 0.15;
  double covisibility_depth_tolerance = 0.02;  // relative depth difference for "seen"
  int max_pair_draws = 32;                     // redraws before accepting a low-overlap pair
  // Pairs whose relative rotation exceeds this are not drawn (a curriculum of small baselines,
  // as between the nearby frames of a video; 180 = every pair).
  double max_rotation_deg = 180.0;
  // Stratification: relative rotation 0-max_rotation_deg in `rotation_bins` bins and occlusion (the
  // pair's lower object visibility ratio) in `occlusion_bins` bins over [0, 1]; each pair is
  // drawn from a uniformly chosen non-empty (rotation, occlusion) cell.
  int rotation_bins = 6;
  int occlusion_bins = 3;
  // Share of drawn pairs per rotation bin (one relative weight >= 0 per bin, bins with no
  // candidate pair get none). Empty: the uniform cell rule above, where a pair refused for low
  // co-visibility is redrawn from any cell (so far bins, refused more often, end up rarer than
  // 1 / rotation_bins). Given: the bin is drawn by these weights, the occlusion cell uniformly
  // among the bin's non-empty ones, and redraws stay in the drawn bin, so each bin's share of
  // the pairs is its weight's share.
  std::vector<double> rotation_bin_weights;
  // Colour jitter per view: factors drawn uniformly from [1 - x, 1 + x]; hue shift in turns.
  double brightness = 0.25;
  double contrast = 0.25;
  double saturation = 0.25;
  double hue = 0.03;
  bool symmetrize = true;   // every pair appears as (A, B) and (B, A) in the same batch
  // Read every shard whole at start and compare its content checksum with datagen's sidecar
  // (shard sizes are always compared).
  bool verify_checksums = true;
  // Ground-truth correspondences (train/correspondences.h) sampled per pair for the matching
  // head's loss; used only when the model has a matching head (MASt3R: 8192 at 512 x 384, the
  // same share of pixels at 128 x 96 is 512).
  int matches_per_pair = 512;
  // 0: matches sampled uniformly over pixels (MASt3R); > 0: at most one per match_cell x
  // match_cell cell of each view (train/correspondences.h), e.g. the patch size.
  int match_cell = 0;
  int prefetch_batches = 3; // batches prepared ahead by the loader thread (the memory bound)
  // Pairs rendered on the fly (train/online_scenes.h): each training pair is, with probability
  // online_share, drawn from a fresh scene rendered with the datagen config online_config
  // (e.g. the config that made the shards) instead of from the shards; 0 = shards only (the
  // shards are still read for the rest and for their scene index). Validation never renders.
  double online_share = 0.0;
  std::string online_config;

  template <typename V>
  void visit(V& v) {
    v("resolutions", resolutions, "training input sizes [width, height]");
    v("crop", crop, "crop rule: full | hand-object (nn::CropMode)");
    v("crop_margin", crop_margin, "hand-object crop: free share of the half-size around the hand-object");
    v("max_zoom", max_zoom, "full crop: largest zoom over the covering scale; hand-object: largest zoom-out");
    v("min_covisibility", min_covisibility, "minimum pair co-visibility (0..1)");
    v("covisibility_depth_tolerance", covisibility_depth_tolerance, "relative depth tolerance of the co-visibility test");
    v("max_pair_draws", max_pair_draws, "pair redraws before a low-overlap pair is accepted");
    v("max_rotation_deg", max_rotation_deg, "largest relative rotation of a drawn pair, degrees");
    v("rotation_bins", rotation_bins, "relative-rotation strata over 0-max_rotation_deg");
    v("occlusion_bins", occlusion_bins, "object-visibility strata over [0, 1]");
    v("rotation_bin_weights", rotation_bin_weights,
      "relative share of drawn pairs per rotation bin (empty = uniform over cells, redraws anywhere)");
    v("brightness", brightness, "colour jitter: brightness factor range +-");
    v("contrast", contrast, "colour jitter: contrast factor range +-");
    v("saturation", saturation, "colour jitter: saturation factor range +-");
    v("hue", hue, "colour jitter: hue shift range +-, turns");
    v("symmetrize", symmetrize, "both orders of each pair in a batch");
    v("verify_checksums", verify_checksums,
      "check every shard's content checksum against its sidecar when a run starts (not on --resume)");
    v("matches_per_pair", matches_per_pair, "GT correspondences sampled per pair for the matching loss (matching head only)");
    v("match_cell", match_cell, "0 = sample matches over pixels; N = at most one match per N x N cell of each view");
    v("prefetch_batches", prefetch_batches, "batches prepared ahead (memory bound)");
    v("online_share", online_share, "share of training pairs rendered on the fly from fresh scenes (0 = shards only)");
    v("online_config", online_config, "datagen config of the scenes rendered on the fly (data.online_share > 0)");
  }
  void check() const;
};

struct OptimOptions {
  int batch_size = 4;  // items (pairs, both orders counted) per micro-batch per process
  int accumulation = 1;  // micro-batches per optimiser step
  int64_t steps = 4000;  // optimiser steps of the schedule
  double lr = 3e-4;
  double min_lr = 1e-6;
  int64_t warmup_steps = 200;  // linear warm-up from 0, then cosine to min_lr at `steps`
  double beta1 = 0.9;
  double beta2 = 0.95;
  double eps = 1e-8;
  double weight_decay = 0.05;  // not applied to norms, biases, mask_token
  double clip_grad_norm = 1.0; // global L2 norm; 0 = off
  double alpha = 0.2;          // confidence regulariser of the loss
  // Weight of view 2's term (its points in view 1's frame: the half of the loss that carries
  // the relative pose); 1 = DUSt3R's loss. Validation always reports the unweighted loss.
  double cross_view_weight = 1.0;
  // Weight of the relative-rotation term (train/loss.h relative_rotation_loss: ||R - I||^2 of
  // the Kabsch rotation between view 2's GT and predicted points); 0 = off (DUSt3R's loss).
  double pose_weight = 0.0;
  std::vector<std::string> freeze;  // parameter-name prefixes kept fixed, e.g. "enc_", "patch_embed"
  // "prefix=factor" entries: parameters whose name starts with prefix learn at factor times the
  // schedule's rate (the longest matching prefix wins), e.g. "dec_blocks.5.=10" for a block grown
  // as the identity (nn/model/grow.h), whose zero residual output a small rate barely moves.
  std::vector<std::string> lr_scale;
  int max_bad_steps = 10;      // consecutive non-finite steps before the run stops
  // Matching head only (train/matching_loss.h): total = regression + matching_weight * matching.
  double matching_weight = 0.075;
  double matching_temperature = 0.05;
  double matching_alpha = 10.0;

  template <typename V>
  void visit(V& v) {
    v("batch_size", batch_size, "items per micro-batch per process");
    v("accumulation", accumulation, "micro-batches per optimiser step");
    v("steps", steps, "optimiser steps of the schedule");
    v("lr", lr, "peak learning rate");
    v("min_lr", min_lr, "final learning rate of the cosine");
    v("warmup_steps", warmup_steps, "linear warm-up steps");
    v("beta1", beta1, "AdamW beta1");
    v("beta2", beta2, "AdamW beta2");
    v("eps", eps, "AdamW epsilon");
    v("weight_decay", weight_decay, "AdamW decoupled weight decay (weights only)");
    v("clip_grad_norm", clip_grad_norm, "global gradient-norm clip, 0 = off");
    v("alpha", alpha, "loss: C*l - alpha*log C");
    v("cross_view_weight", cross_view_weight, "loss: weight of view 2's term (points in view 1's frame); 1 = DUSt3R");
    v("pose_weight", pose_weight, "loss: weight of the relative-rotation term ||R - I||^2 of view 2; 0 = off");
    v("freeze", freeze, "parameter-name prefixes to freeze");
    v("lr_scale", lr_scale, "'prefix=factor' entries: those parameters learn at factor x the rate (longest prefix wins)");
    v("max_bad_steps", max_bad_steps, "consecutive non-finite steps before stopping");
    v("matching_weight", matching_weight, "weight of the matching head's InfoNCE loss (matching head only)");
    v("matching_temperature", matching_temperature, "InfoNCE temperature");
    v("matching_alpha", matching_alpha, "matching loss: conf*l - alpha*log conf");
  }
  void check() const;
};

struct RunOptions {
  int64_t log_every = 10;          // steps between log lines / JSONL records
  int64_t checkpoint_every = 250;  // steps between checkpoints
  int keep_last = 3;               // step checkpoints kept (plus best)
  int64_t val_every = 500;         // steps between validations (0 = only at the end)
  int val_pairs = 48;              // held-out pairs (each evaluated in both orders)
  uint64_t val_seed = 12345;
  double max_minutes = 0;          // wall-clock bound of this invocation (0 = none)
  int threads = 0;                 // nn thread budget (0 = HOST3R_NUM_THREADS / cores)
  // GEMM backend of the run (nn/autograd/gemm.h): auto (HOST3R_GEMM, else float32 AVX-512) |
  // openblas | avx512 | avx512_bf16 (inputs rounded to bfloat16, float32 accumulation).
  std::string gemm = "auto";
  // Held-out pairs measured as `host3r infer --rotation-gain G` measures a pair (each direction's
  // rotation angle times G about the hand-object's centre; infer/pair_measurement.h); 1 = off.
  double val_rotation_gain = 1.0;
  // The rotation-bin shares of the validation draw (data.rotation_bin_weights' meaning, over
  // data.rotation_bins); empty = the default stratification, whatever the recipe trains on.
  // [1, 1, 1, 1, 1, 1] draws as many pairs per 30-deg bin as a turntable's complete graph has.
  std::vector<double> val_rotation_bin_weights;

  template <typename V>
  void visit(V& v) {
    v("log_every", log_every, "steps between log records");
    v("checkpoint_every", checkpoint_every, "steps between checkpoints");
    v("keep_last", keep_last, "step checkpoints kept");
    v("val_every", val_every, "steps between validations (0 = end only)");
    v("val_pairs", val_pairs, "held-out pairs per validation");
    v("val_seed", val_seed, "seed of the validation pair draw");
    v("max_minutes", max_minutes, "stop cleanly with a checkpoint after this long (0 = no bound)");
    v("threads", threads, "thread budget (0 = default)");
    v("gemm", gemm, "GEMM backend: auto | openblas | avx512 | avx512_bf16");
    v("val_rotation_gain", val_rotation_gain, "validation pose as infer --rotation-gain G (1 = off)");
    v("val_rotation_bin_weights", val_rotation_bin_weights,
      "rotation-bin shares of the validation pairs ([] = the default stratification)");
  }
  void check() const;
};

struct TrainConfig {
  std::string model = "configs/model/host3r_tiny.yaml";  // model config YAML
  std::string init;  // optional weights to fine-tune from (.safetensors/.pth); empty = from scratch
  uint64_t seed = 1;
  DataOptions data;
  OptimOptions optim;
  RunOptions run;

  template <typename V>
  void visit(V& v) {
    v("model", model, "model config YAML");
    v("init", init, "weights to start from (empty = random init)");
    v("seed", seed, "seed of initialisation, sampling and augmentation");
    v("data", data);
    v("optim", optim);
    v("run", run);
  }
};

}  // namespace host3r::train
