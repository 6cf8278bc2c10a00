#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/util/log.h"
#include "recon/recon_run.h"

namespace host3r::cli {

int cmd_recon(int argc, char** argv) {
  CLI::App app{command_description("recon"), argv[0]};
  recon::ReconRunOptions o;
  std::string input, out, method = "tsdf", log_level = "info";
  app.add_option("--input", input, "Sequence or `host3r infer` output folder")->required();
  app.add_option("--out", out, "Output folder (mesh.ply/.obj/.glb, recon.json)")->required();
  app.add_option("--method", method, "vh | tsdf | neural")->check(CLI::IsMember({"vh", "tsdf", "neural"}))->capture_default_str();
  app.add_option("--max-frames", o.max_frames, "Use this many frames, evenly spaced (0 = all)")->capture_default_str();
  app.add_option("--resolution", o.vh.resolution, "Cells along the longest side of the volume (vh and tsdf)")
      ->capture_default_str();
  app.add_option("--vh-coarse", o.vh.coarse_resolution, "vh: cells along the longest side of the first level")
      ->capture_default_str();
  app.add_option("--truncation", o.tsdf.truncation_voxels, "tsdf: truncation distance in voxels")->capture_default_str();
  app.add_option("--free-space-weight", o.tsdf.free_space_weight,
                 "tsdf: weight of the free-space observation of background mask pixels (0 = off)")
      ->capture_default_str();
  bool no_confidence = false;
  app.add_flag("--no-confidence", no_confidence, "tsdf: ignore the depth's confidence channel");
  app.add_option("--min-component", o.vh.min_component_fraction,
                 "Drop surface components smaller than this fraction of the largest")
      ->capture_default_str();
  app.add_option("--refine-poses", o.refine_poses,
                 "Refine the poses from depth before reconstructing (recon/pose_refine.h): none | depth")
      ->check(CLI::IsMember({"none", "depth"}))
      ->capture_default_str();
  app.add_option("--refine-rounds", o.refine.rounds, "depth refinement: joint Gauss-Newton rounds")->capture_default_str();
  app.add_option("--refine-neighbours", o.refine.neighbours, "depth refinement: frames each frame is aligned to")
      ->capture_default_str();
  app.add_option("--refine-start-gate", o.refine.start_gate,
                 "depth refinement: first correspondence distance, x scene radius")
      ->capture_default_str();
  app.add_option("--pose-prior-weight", o.pose_prior_weight,
                 "depth refinement: weight of INPUT/edges.json's relative rotations (0 = off)")
      ->capture_default_str();
  auto& n = o.neural;
  app.add_option("--neural-init", o.neural_init, "neural: field to pretrain to: auto (tsdf with depth, else vh) | tsdf | vh")
      ->check(CLI::IsMember({"auto", "tsdf", "vh"}))
      ->capture_default_str();
  app.add_option("--init-resolution", o.init_resolution, "neural: resolution of the initial field")->capture_default_str();
  app.add_option("--iterations", n.iterations, "neural: training steps")->capture_default_str();
  app.add_option("--rays", n.rays, "neural: rays per step")->capture_default_str();
  app.add_option("--coarse-samples", n.coarse_samples, "neural: stratified samples per ray")->capture_default_str();
  app.add_option("--fine-samples", n.fine_samples, "neural: importance samples per ray")->capture_default_str();
  app.add_option("--hidden", n.hidden, "neural: SDF network width")->capture_default_str();
  app.add_option("--frequencies", n.frequencies, "neural: positional-encoding frequencies")->capture_default_str();
  app.add_option("--pretrain-iterations", n.pretrain_iterations, "neural: steps fitting the initial field")
      ->capture_default_str();
  app.add_option("--lr", n.lr, "neural: network learning rate")->capture_default_str();
  app.add_option("--pose-lr", n.pose_lr, "neural: rotation-correction learning rate (rad)")->capture_default_str();
  app.add_option("--pose-translation-lr", n.pose_translation_lr,
                 "neural: translation-correction learning rate (box half sizes)")
      ->capture_default_str();
  app.add_option("--anneal-iterations", n.anneal_iterations,
                 "neural: coarse-to-fine positional encoding (BARF) over the first N steps; 0 = off")
      ->capture_default_str();
  bool no_pose_refinement = false;
  app.add_flag("--no-pose-refinement", no_pose_refinement, "neural: keep the input poses fixed");
  app.add_option("--mesh-resolution", n.mesh_resolution, "neural: grid of the extracted surface")->capture_default_str();
  app.add_option("--seed", n.seed, "neural: random seed")->capture_default_str();
  bool no_progress = false;
  app.add_flag("--no-progress", no_progress, "no progress line");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  HOST3R_PARSE(app, argc, argv);
  core::set_log_level(core::parse_log_level(log_level));
  o.input = input;
  o.out = out;
  o.method = recon::parse_recon_method(method);
  o.tsdf.resolution = o.vh.resolution;
  o.tsdf.min_component_fraction = o.vh.min_component_fraction;
  o.tsdf.use_confidence = !no_confidence;
  o.neural.refine_poses = !no_pose_refinement;
  o.neural.min_component_fraction = o.vh.min_component_fraction;
  o.progress = !no_progress;
  const recon::ReconRunReport r = recon::run_recon(o);
  fmt::print("wrote {}: {} mesh of {} vertices, {} faces from {} frames in {:.1f} s\n", out, method,
             r.mesh.vertices.size(), r.mesh.faces.size(), r.frames, r.seconds);
  return 0;
}

}  // namespace host3r::cli
