#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <array>
#include <filesystem>
#include <memory>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/log.h"
#include "eval/colmap_peer.h"
#include "eval/pose_eval_run.h"
#include "eval/recon_eval_run.h"
#include "eval/report.h"
#include "eval/showme.h"
#include "eval/synthetic.h"

namespace host3r::cli {

namespace fs = std::filesystem;

namespace {

struct PoseFlags {
  std::string alignment = "similarity", positions = "camera-centre";
  double first_frame_scale = 0.0;
  void add(CLI::App* app) {
    app->add_option("--alignment", alignment, "similarity (the protocol) | first-frame (a named deviation)")
        ->check(CLI::IsMember({"similarity", "first-frame"}));
    app->add_option("--first-frame-scale", first_frame_scale, "first-frame alignment: fixed scale (<= 0: fitted)");
    app->add_option("--positions", positions,
                    "camera-centre (the protocol) | script (cam_from_obj translations, as the public script; a "
                    "named deviation)")
        ->check(CLI::IsMember({"camera-centre", "script"}));
  }
  eval::PoseEvalOptions options() const {
    eval::PoseEvalOptions o;
    o.alignment = alignment == "similarity" ? eval::PoseAlignment::kSimilarity : eval::PoseAlignment::kFirstFrame;
    o.positions = positions == "camera-centre" ? eval::PositionSource::kCameraCentre
                                               : eval::PositionSource::kCamFromObjTranslation;
    o.first_frame_scale = first_frame_scale;
    return o;
  }
};

struct ReconFlags {
  bool icp = false, no_normals = false;
  int64_t samples = 100000;
  uint64_t seed = 0;
  void add(CLI::App* app) {
    app->add_flag("--icp", icp, "refine the alignment by point-to-point ICP (max correspondence 0.1 m)");
    app->add_option("--samples", samples, "surface samples per mesh (protocol: 100000)");
    app->add_option("--seed", seed, "sampling seed");
    app->add_flag("--no-normals", no_normals, "skip normal consistency");
  }
  eval::ReconEvalOptions options() const {
    eval::ReconEvalOptions o;
    o.icp = icp;
    o.num_samples = samples;
    o.seed = seed;
    o.normal_consistency = !no_normals;
    return o;
  }
};

std::vector<eval::ReconSequenceInput> showme_recon_inputs(const fs::path& root, const fs::path& pred_dir) {
  core::require_exists(pred_dir, "prediction folder");
  std::vector<eval::ReconSequenceInput> inputs;
  for (const auto& name : eval::list_gt_sequences(root)) {
    const eval::GtSequence seq = eval::read_gt_sequence(root / name);
    inputs.push_back({name, seq.ho_mesh_path, seq.mesh_in_showme_units, eval::find_sequence_mesh(pred_dir, name)});
  }
  if (inputs.empty()) core::throw_input_error("{}: no SHOWMe sequence folders inside", root.string());
  return inputs;
}

void finish(const eval::EvalReport& report, const std::string& out) {
  eval::write_report(report, out);
  fmt::print("{}", eval::report_markdown(report));
  fmt::print("\nwrote {}/results.json, report.md, report.html\n", out);
}

// host3r eval poses
struct Poses {
  std::vector<std::string> gt, est, names;
  std::string est_dir, showme_root, out, method = "host3r";
  PoseFlags pose_flags;

  void add(CLI::App& sub) {
    sub.add_option("--gt", gt,
                   "GT per sequence: a poses JSON file, a SHOWMe sequence folder (icp_res/%010d/f_trans.txt), a "
                   "'host3r datagen sequence' folder (poses.json) or an HO3D sequence folder (meta/%04d.pkl); "
                   "repeat for several sequences");
    sub.add_option("--est", est, "estimated poses JSON per sequence, in the order of --gt ('-' = no output)");
    sub.add_option("--name", names, "sequence names, in the order of --gt (default: file stem / folder name)");
    sub.add_option("--showme-root", showme_root, "evaluate every sequence of a SHOWMe root ...");
    sub.add_option("--est-dir", est_dir, "... against <est-dir>/<seq>.json or <est-dir>/<seq>/poses.json");
    sub.add_option("--out", out, "output folder")->required();
    sub.add_option("--method", method, "label of the results in the tables");
    pose_flags.add(&sub);
  }

  int run() {
    std::vector<eval::PoseSequenceInput> inputs;
    if (!showme_root.empty()) {
      if (!gt.empty() || !est.empty()) core::throw_input_error("--showme-root excludes --gt/--est");
      if (est_dir.empty()) core::throw_input_error("--showme-root needs --est-dir");
      inputs = eval::showme_root_inputs(showme_root, est_dir);
    } else {
      if (gt.empty()) core::throw_input_error("give --gt (with --est) or --showme-root (with --est-dir)");
      if (est.size() != gt.size()) {
        core::throw_input_error("{} --gt but {} --est: give one estimate (or '-') per GT", gt.size(), est.size());
      }
      if (!names.empty() && names.size() != gt.size()) {
        core::throw_input_error("{} --gt but {} --name: give one name per GT or none", gt.size(), names.size());
      }
      for (size_t i = 0; i < gt.size(); ++i) {
        eval::PoseSequenceInput in{names.empty() ? std::string() : names[i], gt[i], std::nullopt};
        if (est[i] != "-") in.estimate = fs::path(est[i]);
        inputs.push_back(std::move(in));
      }
    }
    finish(eval::run_pose_evaluation(inputs, pose_flags.options(), method), out);
    return 0;
  }
};

// host3r eval recon
struct Recon {
  std::vector<std::string> gt_meshes, pred_meshes, names;
  std::string pred_dir, pose_results, showme_root, out, method = "host3r";
  ReconFlags recon_flags;

  void add(CLI::App& sub) {
    sub.add_option("--gt-mesh", gt_meshes, "GT mesh per sequence (metres); repeat for several sequences");
    sub.add_option("--pred-mesh", pred_meshes, "predicted mesh per sequence, in the order of --gt-mesh ('-' = none)");
    sub.add_option("--name", names, "sequence names, in the order of --gt-mesh (default: predicted file stem)");
    sub.add_option("--showme-root", showme_root,
                   "evaluate every sequence of a SHOWMe root (gt_mesh/ho/homesh.obj, mm meshes rescaled) ...");
    sub.add_option("--pred-dir", pred_dir, "... against <pred-dir>/<seq>.{ply,obj,glb,off,stl} or <seq>/mesh.{ply,obj}");
    sub.add_option("--pose-results", pose_results,
                   "results.json of 'host3r eval poses': its per-sequence est_to_gt similarity brings each "
                   "prediction into the GT frame (default: predictions are in the GT frame already)");
    sub.add_option("--out", out, "output folder")->required();
    sub.add_option("--method", method, "label of the results in the tables");
    recon_flags.add(&sub);
  }

  int run() {
    std::vector<eval::ReconSequenceInput> inputs;
    if (!showme_root.empty()) {
      if (!gt_meshes.empty() || !pred_meshes.empty()) core::throw_input_error("--showme-root excludes --gt-mesh/--pred-mesh");
      if (pred_dir.empty()) core::throw_input_error("--showme-root needs --pred-dir");
      inputs = showme_recon_inputs(showme_root, pred_dir);
    } else {
      if (gt_meshes.empty()) core::throw_input_error("give --gt-mesh (with --pred-mesh) or --showme-root (with --pred-dir)");
      if (pred_meshes.size() != gt_meshes.size()) {
        core::throw_input_error("{} --gt-mesh but {} --pred-mesh: give one prediction (or '-') per GT",
                                gt_meshes.size(), pred_meshes.size());
      }
      if (!names.empty() && names.size() != gt_meshes.size()) {
        core::throw_input_error("{} --gt-mesh but {} --name: give one name per GT or none", gt_meshes.size(),
                                names.size());
      }
      for (size_t i = 0; i < gt_meshes.size(); ++i) {
        eval::ReconSequenceInput in{names.empty() ? fs::path(gt_meshes[i]).stem().string() : names[i], gt_meshes[i],
                                    false, std::nullopt};
        if (pred_meshes[i] != "-") in.pred_mesh = fs::path(pred_meshes[i]);
        inputs.push_back(std::move(in));
      }
    }
    const auto sims = pose_results.empty() ? std::map<std::string, core::Sim3d>()
                                           : eval::read_pose_similarities(pose_results);
    eval::EvalReport report;
    report.method = method;
    eval::run_recon_evaluation(inputs, recon_flags.options(), sims, report);
    finish(report, out);
    return 0;
  }
};

// host3r eval run
struct Run {
  std::vector<std::string> sequences, run_est, run_meshes, names;
  std::string showme_root, est_dir, out, method = "host3r";
  PoseFlags pose_flags;
  ReconFlags recon_flags;

  void add(CLI::App& sub) {
    sub.add_option("--showme-root", showme_root, "root of SHOWMe and/or 'host3r datagen sequence' folders ...");
    sub.add_option("--est-dir", est_dir, "... with <est-dir>/<seq>.json (or <seq>/poses.json) poses and "
                   "<est-dir>/<seq>.{ply,obj,...} (or <seq>/mesh.{ply,obj}) meshes");
    sub.add_option("--sequence", sequences, "or: a GT sequence folder (SHOWMe or 'host3r datagen sequence'); repeatable");
    sub.add_option("--est", run_est, "estimate per --sequence: poses JSON or a 'host3r infer' output folder ('-' = none)");
    sub.add_option("--mesh", run_meshes, "mesh per --sequence: a file or a 'host3r recon' output folder ('-' = none; "
                   "default: no reconstruction evaluation)");
    sub.add_option("--name", names, "names per --sequence (default: folder name)");
    sub.add_option("--out", out, "output folder")->required();
    sub.add_option("--method", method, "label of the results in the tables");
    pose_flags.add(&sub);
    recon_flags.add(&sub);
  }

  int run() {
    std::vector<eval::PoseSequenceInput> pose_inputs;
    std::vector<eval::ReconSequenceInput> recon_inputs;
    if (!showme_root.empty()) {
      if (!sequences.empty()) core::throw_input_error("--showme-root excludes --sequence");
      if (est_dir.empty()) core::throw_input_error("--showme-root needs --est-dir");
      pose_inputs = eval::showme_root_inputs(showme_root, est_dir);
      recon_inputs = showme_recon_inputs(showme_root, est_dir);
    } else {
      if (sequences.empty()) core::throw_input_error("give --showme-root (with --est-dir) or --sequence (with --est)");
      if (run_est.size() != sequences.size()) {
        core::throw_input_error("{} --sequence but {} --est: give one estimate (or '-') per sequence", sequences.size(),
                                run_est.size());
      }
      if (!run_meshes.empty() && run_meshes.size() != sequences.size()) {
        core::throw_input_error("{} --sequence but {} --mesh: give one mesh (or '-') per sequence, or none",
                                sequences.size(), run_meshes.size());
      }
      if (!names.empty() && names.size() != sequences.size()) {
        core::throw_input_error("{} --sequence but {} --name: give one name per sequence or none", sequences.size(),
                                names.size());
      }
      for (size_t i = 0; i < sequences.size(); ++i) {
        const eval::GtSequence seq = eval::read_gt_sequence(sequences[i]);
        const std::string name = names.empty() ? seq.name : names[i];
        pose_inputs.push_back({name, sequences[i], eval::resolve_estimate_poses(run_est[i])});
        if (!run_meshes.empty()) {
          recon_inputs.push_back({name, seq.ho_mesh_path, seq.mesh_in_showme_units,
                                  eval::resolve_estimate_mesh(run_meshes[i])});
        }
      }
    }
    eval::EvalReport report = eval::run_pose_evaluation(pose_inputs, pose_flags.options(), method);
    std::map<std::string, core::Sim3d> sims;
    for (const auto& s : report.poses) {
      if (s.num_recovered > 0) sims[s.name] = s.est_to_gt;
    }
    if (!recon_inputs.empty()) eval::run_recon_evaluation(recon_inputs, recon_flags.options(), sims, report);
    finish(report, out);
    return 0;
  }
};

// host3r eval colmap
struct Colmap {
  eval::ColmapPeerOptions peer;
  std::string peer_frames, peer_masks, peer_out;
  bool expert = false;

  void add(CLI::App& sub) {
    sub.add_option("--frames", peer_frames, "frames folder (e.g. SEQ/rgb)")->required();
    sub.add_option("--masks", peer_masks, "masks folder with the same file names (0 = ignored)");
    sub.add_option("--out", peer_out, "output folder")->required();
    sub.add_option("--colmap", peer.colmap, "COLMAP executable");
    sub.add_option("--camera-model", peer.camera_model, "COLMAP camera model (one shared camera, focal unknown)");
    sub.add_option("--matcher", peer.matcher, "exhaustive | sequential")
        ->check(CLI::IsMember({"exhaustive", "sequential"}));
    sub.add_option("--threads", peer.threads, "COLMAP threads");
    sub.add_option("--max-image-size", peer.max_image_size, "SiftExtraction.max_image_size");
    sub.add_flag("--expert", expert,
                 "try what an expert would (camera models SIMPLE_RADIAL / SIMPLE_PINHOLE / PINHOLE, guided "
                 "matching, relaxed mapper minimums, sequential matching, masks off) and keep the reconstruction "
                 "that registers the most frames (ties: lowest reprojection error); every attempt is in "
                 "colmap_peer.json");
    sub.add_option("--budget", peer.budget_s, "--expert: start no further attempt after this many seconds (0 = none)")
        ->check(CLI::NonNegativeNumber);
  }

  int run() {
    peer.frames = peer_frames;
    if (!peer_masks.empty()) peer.masks = fs::path(peer_masks);
    peer.out = peer_out;
    if (expert) peer.attempts = eval::expert_attempts(peer.masks.has_value());
    const eval::ColmapPeerResult r = eval::run_colmap_peer(peer);
    for (const auto& a : r.attempts) {
      fmt::print("  attempt {:<48} {:>3}/{} frames, {} model(s), {:.2f} px, {:.1f} s\n", a.attempt.label(),
                 a.num_registered, r.num_frames, a.num_models, a.mean_reprojection_error_px, a.seconds);
    }
    fmt::print("COLMAP registered {}/{} frames ({} model(s){}) in {:.1f} s; wrote {}/poses.json, colmap_peer.json\n",
               r.num_registered, r.num_frames, r.num_models,
               r.chosen >= 0 ? ", kept: " + r.attempts[r.chosen].attempt.label() : std::string(), r.seconds, peer_out);
    return 0;
  }
};

const std::array kEvalSubcommands = {
    Subcommand{"poses",
               "Rigid pose metrics: RRE/RTE over all frame pairs, detection rate, threshold scores over "
               "N^2; writes results.json, report.md, report.html",
               subcommand_setup<Poses>},
    Subcommand{"recon",
               "Reconstruction metrics: accuracy, completion, ratios and F-score at 5 mm, normal "
               "consistency, reconstruction rate",
               subcommand_setup<Recon>},
    Subcommand{"run",
               "Poses and reconstruction of every sequence (a SHOWMe or synthetic root, or listed "
               "sequence folders) in one report; meshes are aligned with each sequence's pose similarity",
               subcommand_setup<Run>},
    Subcommand{"colmap",
               "Peer: run Debian's COLMAP (CPU, unknown focal, masks applied) on the frames and write "
               "its poses in the 'host3r infer' layout (poses.json with failed frames, intrinsics.json, "
               "points.ply, colmap/*.txt) for 'host3r eval run --est'",
               subcommand_setup<Colmap>},
};

}  // namespace

int cmd_eval(int argc, char** argv) {
  CLI::App app{command_description("eval"), argv[0]};
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off");
  return run_subcommands(app, kEvalSubcommands, argc, argv,
                         [&log_level] { core::set_log_level(core::parse_log_level(log_level)); });
}

}  // namespace host3r::cli
