#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/util/check.h"
#include "infer/run_infer.h"
#include "nn/autograd/threads.h"

namespace host3r::cli {

int cmd_infer(int argc, char** argv) {
  CLI::App app{command_description("infer"), argv[0]};
  infer::InferCommand c;
  std::string robust, rotation_robust = "none", translation_robust = "huber", translation_scale = "measured";
  std::string direction = "mean";
  std::string relative_pose = "procrustes";
  int threads = 0;
  app.add_option("--frames", c.frames, "image folder (numbered files) or video file")->required();
  app.add_option("--masks", c.masks, "mask folder (same frame numbers, non-zero = hand-object)");
  app.add_option("--weights", c.weights, "network weights (.safetensors with metadata host3r.model_config)");
  app.add_option("--model-config", c.model_config, "model config YAML (overrides the weights' metadata)");
  app.add_option("--pointmaps-from-depth", c.depth_dir,
                 "ground-truth mode: a sequence folder (depth/, intrinsics.json, poses.json) or its depth/ folder; "
                 "pointmaps from GT depth and poses instead of the network");
  app.add_option("--out", c.out, "output folder")->required();
  app.add_option("--num-frames", c.num_frames, "evenly spaced frames to use (<= 0: all)")->capture_default_str();
  app.add_option("--pairs", c.pairs,
                 "auto (similar:10 with the network, all with --pointmaps-from-depth) | all | window:K | knn:K | "
                 "similar:K (consecutive frames + each frame's K most similar by its encoder features, chosen "
                 "before the pair forwards) | ladder:K (each frame with the frames 1, 2, 4, ..., 2^(K-1) later)")
      ->capture_default_str();
  app.add_option("--crop", c.crop,
                 "hand-object: crop every frame to one centred rectangle around the masks' union (needs --masks); "
                 "full: the whole frame")
      ->capture_default_str();
  app.add_option("--crop-margin", c.crop_margin, "hand-object crop: free share of the half-size around the masks")
      ->capture_default_str();
  app.add_flag("--shared-focal", c.options.shared_focal, "one focal (the median) for every frame");
  app.add_option("--focal", c.focal_px,
                 "known camera focal in pixels of the input frames (a calibrated camera): no focal estimation")
      ->check(CLI::PositiveNumber);
  app.add_option("--direction", direction,
                 "pair measurement from the two PnP directions: mean (their midpoint) | best (more inliers)")
      ->check(CLI::IsMember({"mean", "best"}))
      ->capture_default_str();
  app.add_option("--relative-pose", relative_pose,
                 "pose of a directed pair: pnp (PnP RANSAC of view b's points in camera a on b's pixels) | procrustes "
                 "(3-D alignment of view b's two pointmaps; PnP still verifies the pair) | matches (the matching "
                 "head's reciprocal matches with each view's own pointmap; models with a matching head)")
      ->check(CLI::IsMember({"pnp", "procrustes", "matches"}))
      ->capture_default_str();
  app.add_option("--rotation-gain", c.options.rotation_gain,
                 "each directed pair's rotation angle times this, about the hand-object's centre, before the "
                 "edge is measured (the correction of a network that shrinks its rotations; 1 = off)")
      ->check(CLI::Range(0.25, 4.0))
      ->capture_default_str();
  app.add_option("--photometric", c.photometric,
                 "auto (on with the network, off with --pointmaps-from-depth) | on | off: refine each close pair's "
                 "pose by direct photometric alignment of the two frames (view a's own depth warps its hand-object "
                 "pixels into view b; Gauss-Newton, coarse to fine); edges.json says per direction whether it was kept")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  app.add_option("--photometric-max-deg", c.options.photometric_max_deg,
                 "--photometric refines the directions whose pose turns by less than this")
      ->check(CLI::Range(0.0, 180.0))
      ->capture_default_str();
  app.add_option("--batch-size", c.options.batch_size, "directed pairs per network forward")->capture_default_str();
  app.add_option("--encoder-reuse", c.encoder_reuse,
                 "encode each frame once and reuse it in every pair (true) or encode per pair (false; same bits)")
      ->capture_default_str();
  app.add_option("--gemm", c.gemm,
                 "network GEMMs: auto (HOST3R_GEMM, else float32 avx512 where the CPU has it) | avx512 | "
                 "avx512_bf16 (bfloat16 inputs, float32 accumulation: ~0.65x the time of a ViT-L pair) | openblas")
      ->capture_default_str();
  app.add_option("--conf-threshold", c.options.pnp.confidence_threshold, "PnP uses pixels with confidence above this")
      ->capture_default_str();
  app.add_option("--conf-quantile", c.options.pnp.confidence_quantile,
                 "PnP threshold capped at this quantile of a view's confidences (0 = absolute threshold only)")
      ->capture_default_str();
  app.add_option("--reproj-px", c.options.pnp.reprojection_px, "PnP inlier threshold, pixels")->capture_default_str();
  app.add_option("--min-inliers", c.options.filter.min_inliers, "edge filter: minimum PnP inliers")->capture_default_str();
  app.add_option("--min-inlier-ratio", c.options.filter.min_inlier_ratio, "edge filter: minimum PnP inlier ratio")
      ->capture_default_str();
  app.add_option("--relative-confidence", c.options.relative_confidence,
                 "edge filter: drop edges whose mean mask confidence is below this x the median")
      ->capture_default_str();
  app.add_option("--robust", robust,
                 "robust IRLS kernel for both rotation and translation averaging: none | huber | gm")
      ->check(CLI::IsMember({"none", "huber", "gm"}));
  app.add_option("--rotation-robust", rotation_robust,
                 "robust IRLS kernel of the rotation averaging (overrides --robust): none | huber | gm")
      ->check(CLI::IsMember({"none", "huber", "gm"}))
      ->capture_default_str();
  app.add_option("--translation-robust", translation_robust,
                 "robust IRLS kernel of the translation averaging (overrides --robust): none | huber | gm")
      ->check(CLI::IsMember({"none", "huber", "gm"}))
      ->capture_default_str();
  app.add_option("--translation-scale", translation_scale,
                 "pairwise translation scale: per-edge (one unknown scale per pair) | measured (the pairs' own "
                 "scales taken as consistent)")
      ->check(CLI::IsMember({"per-edge", "measured"}))
      ->capture_default_str();
  app.add_option("--threads", threads, "network threads (0 = default)");
  HOST3R_PARSE(app, argc, argv);
  if (c.weights.empty() && c.depth_dir.empty())
    core::throw_input_error("host3r infer: give --weights FILE (or --pointmaps-from-depth DIR)");
  auto kernel = [](const std::string& name) {
    return name == "huber" ? infer::RobustKernel::kHuber
           : name == "gm"  ? infer::RobustKernel::kGemanMcClure
                           : infer::RobustKernel::kNone;
  };
  // --robust sets both unless a stage's own flag was given.
  const bool rot_given = app.count("--rotation-robust") > 0, trans_given = app.count("--translation-robust") > 0;
  c.options.global.rotation.robust = kernel(!robust.empty() && !rot_given ? robust : rotation_robust);
  c.options.global.translation.robust = kernel(!robust.empty() && !trans_given ? robust : translation_robust);
  c.options.global.translation.scale =
      translation_scale == "measured" ? infer::TranslationScale::kMeasured : infer::TranslationScale::kPerEdge;
  c.options.direction = direction == "best" ? infer::EdgeDirection::kBest : infer::EdgeDirection::kMean;
  c.options.relative_pose = relative_pose == "procrustes" ? infer::RelativePose::kProcrustes
                            : relative_pose == "matches" ? infer::RelativePose::kMatches
                                                         : infer::RelativePose::kPnp;
  if (threads > 0) nn::set_num_threads(threads);
  infer::run_infer_command(c);
  return 0;
}

}  // namespace host3r::cli
