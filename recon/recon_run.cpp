#include "recon/recon_run.h"

#include <nlohmann/json.hpp>

#include "core/geometry/angles.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/log.h"
#include "core/util/progress.h"
#include "core/util/timer.h"
#include "recon/frame_ops.h"
#include "recon/mesh_export.h"
#include "recon/recon_input.h"
#include "core/io/pose_file.h"

#include <cmath>
#include <memory>

namespace host3r::recon {

using nlohmann::json;

ReconMethod parse_recon_method(const std::string& name) {
  if (name == "vh") return ReconMethod::kVisualHull;
  if (name == "tsdf") return ReconMethod::kTsdf;
  if (name == "neural") return ReconMethod::kNeural;
  core::throw_input_error("reconstruction method must be vh, tsdf or neural, got '{}'", name);
}

std::string recon_method_name(ReconMethod method) {
  switch (method) {
    case ReconMethod::kVisualHull:
      return "vh";
    case ReconMethod::kTsdf:
      return "tsdf";
    case ReconMethod::kNeural:
      return "neural";
  }
  return "?";
}

NeuralInitField neural_init_field(const ReconInput& input, const ReconRunOptions& options) {
  NeuralInitField out;
  out.kind = options.neural_init;
  if (out.kind == "auto") out.kind = input.has_depth() ? "tsdf" : "vh";
  if (out.kind != "tsdf" && out.kind != "vh")
    core::throw_input_error("neural init must be auto, tsdf or vh, got '{}'", options.neural_init);
  if (out.kind == "tsdf") {
    TsdfOptions o = options.tsdf;
    o.resolution = options.init_resolution;
    out.field = tsdf_field(input, o);
  } else {
    VisualHullOptions o = options.vh;
    o.resolution = options.init_resolution;
    o.coarse_resolution = std::min(o.coarse_resolution, o.resolution);
    out.field = visual_hull_field(input, o);
  }
  out.box.min = out.field.origin;
  out.box.max = out.field.origin + out.field.voxel * (out.field.dims.cast<double>() - Eigen::Vector3d::Ones());
  return out;
}

ReconRunReport run_recon(const ReconRunOptions& options) {
  const core::Timer total;
  core::Timer t;
  json timings, stats, opts;
  ReadInputOptions read;
  read.max_frames = options.max_frames;
  read.read_depth = true;
  ReconInput input = read_recon_input(options.input, read);
  timings["read"] = t.seconds();
  HOST3R_LOG_INFO("recon: {} frames from {} ({}{})", input.frames.size(), options.input.string(),
                  input.has_masks() ? "masks" : "no masks", input.has_depth() ? ", depth" : ", no depth");
  t.reset();
  auto write_refined_poses = [&](const std::vector<core::Rigid3d>& poses) {
    std::vector<core::FramePose> out;
    for (size_t i = 0; i < input.frames.size(); ++i) out.push_back({input.frames[i].id, poses[i].matrix()});
    core::ensure_directory(options.out);
    core::write_poses_json(options.out / "poses.json", out);
  };
  json refinement;
  if (options.refine_poses != "none" && options.refine_poses != "depth")
    core::throw_input_error("--refine-poses must be none or depth, got '{}'", options.refine_poses);
  const bool refine = options.refine_poses == "depth";
  if (refine) {
    if (!input.has_depth())
      core::throw_input_error("--refine-poses depth needs depth/ in {}", options.input.string());
    std::vector<RelativePosePrior> priors;
    if (options.pose_prior_weight > 0) {
      const auto edges = options.input / "edges.json";
      if (!std::filesystem::exists(edges))
        core::throw_input_error("--pose-prior-weight {} needs {} (a `host3r infer` output)", options.pose_prior_weight,
                                edges.string());
      priors = read_edge_priors(edges, input, options.pose_prior_weight);
    }
    PoseRefineReport rep;
    const std::vector<core::Rigid3d> refined = refine_poses_from_depth(input, options.refine, priors, &rep);
    for (size_t i = 0; i < refined.size(); ++i) input.frames[i].world_from_cam = refined[i];
    // The neural method refines further and writes its own.
    if (options.method != ReconMethod::kNeural) write_refined_poses(refined);
    json frames_out = json::array();
    std::vector<int64_t> diverged;
    double max_deg = 0;
    for (size_t i = 0; i < rep.frames.size(); ++i) {
      const auto& f = rep.frames[i];
      frames_out.push_back({{"id", input.frames[i].id}, {"correction_deg", f.correction_deg},
                            {"correction", f.correction_m}, {"inlier_fraction", f.inlier_fraction},
                            {"rmse", f.rmse}, {"points", f.points}, {"diverged", f.diverged}});
      if (f.diverged) diverged.push_back(input.frames[i].id);
      else max_deg = std::max(max_deg, f.correction_deg);
    }
    const PoseRefineOptions& ro = options.refine;
    refinement = {{"method", "depth"},
                  {"options", {{"rounds", ro.rounds}, {"points_per_frame", ro.points_per_frame},
                               {"neighbours", ro.neighbours}, {"start_gate", ro.start_gate},
                               {"end_gate", ro.end_gate}, {"point_weight", ro.point_weight},
                               {"symmetric", ro.symmetric}, {"normal_gate_deg", ro.normal_gate_deg},
                               {"damping", ro.damping}, {"max_step_deg", ro.max_step_deg},
                               {"recentre", ro.recentre}, {"min_inlier_fraction", ro.min_inlier_fraction},
                               {"min_inlier_absolute", ro.min_inlier_absolute},
                               {"max_correction_deg", ro.max_correction_deg},
                               {"max_diverged_fraction", ro.max_diverged_fraction}, {"seed", ro.seed},
                               {"pose_prior_weight", options.pose_prior_weight}, {"prior_edges", priors.size()}}},
                  {"scene_radius", rep.scene_radius},
                  {"round_gate", rep.round_gate},
                  {"round_mean_step_deg", rep.round_mean_step_deg},
                  {"round_rmse", rep.round_rmse},
                  {"frames", frames_out},
                  {"diverged", diverged},
                  {"rejected", rep.rejected},
                  {"seconds", rep.seconds}};
    if (rep.rejected)
      HOST3R_LOG_WARN("recon: pose refinement rejected: {} of {} frames diverged (the depth does not support a "
                      "joint alignment); every frame keeps its input pose (recon.json: pose_refinement)",
                      diverged.size(), input.frames.size());
    else
      HOST3R_LOG_INFO("recon: poses refined from depth in {:.1f} s: largest correction {:.2f} deg, {} of {} frames "
                      "diverged (kept as given){}",
                      rep.seconds, max_deg, diverged.size(), input.frames.size(), diverged.empty() ? "" : ": see recon.json");
    timings["refine_poses"] = t.seconds();
    t.reset();
  }
  core::TriangleMesh mesh;
  switch (options.method) {
    case ReconMethod::kVisualHull: {
      VisualHullOptions o = options.vh;
      o.colorize = false;
      VisualHullStats st;
      mesh = visual_hull(input, o, &st);
      opts = {{"resolution", o.resolution}, {"coarse_resolution", o.coarse_resolution},
              {"min_component_fraction", o.min_component_fraction}, {"bounds", input.has_depth() ? "depth" : "mask cones"}};
      stats = {{"levels", st.levels}, {"evaluated_points", st.evaluated_points}, {"final_points", st.final_points},
               {"voxel", st.voxel}};
      break;
    }
    case ReconMethod::kTsdf: {
      TsdfOptions o = options.tsdf;
      o.colorize = false;
      TsdfStats st;
      mesh = tsdf_fusion(input, o, &st);
      opts = {{"resolution", o.resolution}, {"truncation_voxels", o.truncation_voxels},
              {"free_space_weight", o.free_space_weight}, {"use_confidence", o.use_confidence},
              {"min_component_fraction", o.min_component_fraction}};
      stats = {{"voxel", st.voxel}, {"truncation", st.truncation}, {"observed_voxels", st.observed_voxels},
               {"total_voxels", st.total_voxels}, {"confidence_used", st.confidence_used}};
      break;
    }
    case ReconMethod::kNeural: {
      const NeuralInitField start = neural_init_field(input, options);
      const VoxelGrid& field = start.field;
      const Box3d& box = start.box;
      const std::string& init = start.kind;
      timings["init_field"] = t.seconds();
      const NeuralOptions& n = options.neural;
      std::unique_ptr<core::Progress> bar;
      if (options.progress) bar = std::make_unique<core::Progress>("neural", n.iterations);
      const NeuralResult r = neural_reconstruction(input, field, box, n, [&](int, double) {
        if (bar) bar->advance();
      });
      if (bar) bar->finish();
      mesh = r.mesh;
      double max_rot = 0, max_trans = 0;
      json corrections = json::array();
      for (size_t i = 0; i < input.frames.size(); ++i) {
        const PoseChange c = pose_change(input.frames[i].world_from_cam, r.world_from_cam[i]);
        max_rot = std::max(max_rot, c.deg);
        max_trans = std::max(max_trans, c.distance);
        corrections.push_back({{"id", input.frames[i].id}, {"correction_deg", c.deg}, {"correction", c.distance}});
      }
      write_refined_poses(r.world_from_cam);
      opts = {{"init", init}, {"init_resolution", options.init_resolution}, {"iterations", n.iterations},
              {"rays", n.rays}, {"coarse_samples", n.coarse_samples}, {"fine_samples", n.fine_samples},
              {"frequencies", n.frequencies}, {"hidden", n.hidden}, {"sdf_layers", n.sdf_layers},
              {"feature", n.feature}, {"color_hidden", n.color_hidden},
              {"pretrain_iterations", n.pretrain_iterations}, {"pretrain_points", n.pretrain_points},
              {"init_band", n.init_band}, {"lr", n.lr}, {"pose_lr", n.pose_lr},
              {"pose_translation_lr", n.pose_translation_lr}, {"pose_warmup", n.pose_warmup},
              {"anneal_iterations", n.anneal_iterations},
              {"refine_poses", n.refine_poses}, {"mask_weight", n.mask_weight},
              {"eikonal_weight", n.eikonal_weight}, {"eikonal_points", n.eikonal_points}, {"fd_step", n.fd_step},
              {"initial_sharpness", n.initial_sharpness}, {"mesh_resolution", n.mesh_resolution},
              {"min_component_fraction", n.min_component_fraction}, {"seed", n.seed}};
      stats = {{"final_loss", r.stats.loss.empty() ? 0.0 : r.stats.loss.back()},
               {"first_loss", r.stats.loss.empty() ? 0.0 : r.stats.loss.front()},
               {"final_color_loss", r.stats.color_loss.empty() ? 0.0 : r.stats.color_loss.back()},
               {"pretrain_fit", r.stats.pretrain_loss}, {"sharpness", r.stats.sharpness},
               {"max_pose_change_deg", max_rot}, {"max_pose_change_m", max_trans},
               {"frame_pose_change", corrections}, {"pose_step_deg", r.stats.pose_step_deg}};
      timings["pretrain"] = r.stats.seconds_pretrain;
      timings["train"] = r.stats.seconds_train;
      timings["mesh"] = r.stats.seconds_mesh;
      break;
    }
  }
  timings["reconstruct"] = t.seconds();
  t.reset();
  // The neural mesh is already coloured in its refined poses.
  if (options.method != ReconMethod::kNeural) colorize_from_frames(mesh, input);
  timings["colorize"] = t.seconds();
  t.reset();
  write_recon_meshes(options.out, mesh);
  timings["write"] = t.seconds();
  timings["total"] = total.seconds();
  json frames = json::array();
  for (const auto& f : input.frames) frames.push_back(f.id);
  opts["max_frames"] = options.max_frames;
  opts["refine_poses"] = options.refine_poses;
  const json root = {{"format", "host3r.recon"},
                     {"input", std::filesystem::absolute(options.input).string()},
                     {"method", recon_method_name(options.method)},
                     {"options", opts},
                     {"frames", frames},
                     {"failed", input.failed},
                     {"mesh", {{"vertices", mesh.vertices.size()}, {"faces", mesh.faces.size()}}},
                     {"stats", stats},
                     {"pose_refinement", refinement},
                     {"timings_s", timings},
                     {"peak_rss_bytes", core::peak_rss_bytes()}};
  core::write_file_atomic(options.out / "recon.json", root.dump(2));
  ReconRunReport report;
  report.frames = static_cast<int>(input.frames.size());
  report.seconds = total.seconds();
  report.mesh = std::move(mesh);
  return report;
}

}  // namespace host3r::recon
