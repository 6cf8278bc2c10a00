// Perturbation ladder for the depth-based pose refinement (recon/pose_refine.h) on a sequence
// folder with GT poses (`host3r datagen sequence`): for each angle, every frame's pose is
// rotated by that angle about a random axis through the scene centre (the camera orbits the
// hand-object: the object appears turned, as with a wrong pose estimate) and shifted by
// --translation-mm in a random direction; then refined. Per rung: RRE / RTE (the SHOWMe pair
// errors of eval/pose_metrics.h, similarity-aligned), @5deg&5cm, and the TSDF mesh's
// F-score@5mm against the GT mesh (placed by the poses' est->GT similarity, as `host3r eval
// recon --pose-results` does), before and after, with the refinement's seconds.
//   bench_refine --input SEQ [--degrees 2,5,10,15,20] [--gt-mesh SEQ/gt_mesh/ho/homesh.obj]
//                [--depth-from DIR] [--out ladder.json]
//                [--method depth|neural [--no-depth] [--iterations N] [--anneal-iterations N]]
// --method neural refines with the neural stage instead (recon/neural_sdf.h, as `host3r recon
// --method neural`: the SDF pretrained to the TSDF of the perturbed poses, or with --no-depth to
// their visual hull, the image-only route); the scores are the same (the F-score still fuses the
// GT depth in the refined poses, so the two methods' rows compare).
// --depth-from takes the frames of another folder (e.g. a `host3r infer` output: its crops and
// the network's depth) in the sequence's GT poses, the depth times one scale for the whole
// sequence (median GT / network z), so the ladder measures the refinement with network
// geometry; poses are still scored against the GT poses, meshes against the GT mesh.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/geometry/so3.h"
#include "core/io/mesh_io.h"
#include "core/io/pose_file.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/rng.h"
#include "core/util/stats.h"
#include "eval/pose_metrics.h"
#include "eval/recon_metrics.h"
#include "recon/frame_ops.h"
#include "recon/pose_refine.h"
#include "recon/recon_input.h"
#include "recon/neural_sdf.h"
#include "recon/recon_run.h"
#include "recon/tsdf.h"

namespace {

using namespace host3r;

std::vector<core::FramePose> frame_poses(const recon::ReconInput& input, const std::vector<core::Rigid3d>* poses) {
  std::vector<core::FramePose> out;
  for (size_t i = 0; i < input.frames.size(); ++i)
    out.push_back({input.frames[i].id, (poses ? (*poses)[i] : input.frames[i].world_from_cam).matrix()});
  return out;
}

struct Scores {
  double rre = 0, rte = 0, at5 = 0, fscore = 0;
};

Scores score(const recon::ReconInput& gt, const recon::ReconInput& est, const core::TriangleMesh* gt_mesh,
             int samples) {
  Scores s;
  const eval::SequencePoseResult r = eval::evaluate_poses(frame_poses(gt, nullptr), frame_poses(est, nullptr));
  s.rre = r.rre_mean_deg;
  s.rte = r.rte_mean_m;
  for (const auto& t : r.thresholds)
    if (t.threshold.deg == 5 && std::abs(t.threshold.m - 0.05) < 1e-9) s.at5 = t.score_percent;
  if (gt_mesh) {
    core::TriangleMesh mesh;
    try {
      mesh = recon::tsdf_fusion(est, recon::TsdfOptions{});
    } catch (const core::InputError&) {  // poses so far off that the fused volume has no surface: F-score 0
    }
    eval::ReconEvalOptions o;
    o.num_samples = samples;
    o.pred_to_gt = r.est_to_gt;  // as `host3r eval recon --pose-results` places the mesh
    s.fscore = mesh.faces.empty() ? 0.0 : eval::evaluate_reconstruction(mesh, *gt_mesh, o).fscore_percent;
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Pose-refinement perturbation ladder (recon/pose_refine.h)"};
  std::filesystem::path input_dir, gt_mesh_path, depth_from, out;
  std::vector<double> degrees{2, 5, 10, 15, 20};
  double translation_mm = 3;
  uint64_t seed = 1;
  int samples = 100000;
  recon::PoseRefineOptions o;
  std::string method = "depth";
  bool no_depth = false;
  recon::NeuralOptions neural;
  app.add_option("--input", input_dir, "sequence folder with GT poses and depth")->required();
  app.add_option("--degrees", degrees, "perturbation angles")->delimiter(',')->capture_default_str();
  app.add_option("--translation-mm", translation_mm)->capture_default_str();
  app.add_option("--seed", seed)->capture_default_str();
  app.add_option("--gt-mesh", gt_mesh_path, "GT mesh (default INPUT/gt_mesh/ho/homesh.obj; 'none' skips F-score)");
  app.add_option("--depth-from", depth_from, "take frames and depth from this folder (one scale to the GT)");
  std::filesystem::path poses_from;
  app.add_option("--poses-from", poses_from,
                 "one extra row: start from this poses.json (e.g. infer's), similarity-aligned to the GT");
  double prior_weight = 0;
  app.add_option("--prior-weight", prior_weight,
                 "--poses-from row: the edges.json beside that poses.json as rotation priors with this weight")
      ->capture_default_str();
  app.add_option("--samples", samples, "surface samples of the F-score")->capture_default_str();
  app.add_option("--rounds", o.rounds)->capture_default_str();
  app.add_option("--neighbours", o.neighbours)->capture_default_str();
  app.add_option("--start-gate", o.start_gate)->capture_default_str();
  app.add_option("--end-gate", o.end_gate)->capture_default_str();
  app.add_option("--points", o.points_per_frame)->capture_default_str();
  app.add_option("--method", method, "depth (recon/pose_refine.h) | neural (recon/neural_sdf.h)")
      ->check(CLI::IsMember({"depth", "neural"}))
      ->capture_default_str();
  app.add_flag("--no-depth", no_depth, "neural: the frames without depth (visual-hull initialisation)");
  app.add_option("--iterations", neural.iterations, "neural: steps")->capture_default_str();
  app.add_option("--anneal-iterations", neural.anneal_iterations, "neural: BARF annealing steps (0 = off)")
      ->capture_default_str();
  app.add_option("--pose-lr", neural.pose_lr, "neural: rotation-correction learning rate (rad)")->capture_default_str();
  app.add_option("--out", out, "JSON of the rows");
  CLI11_PARSE(app, argc, argv);
  try {
    recon::ReconInput gt = recon::read_recon_input(input_dir);
    if (!depth_from.empty()) {
      // The other folder's frames (its crop intrinsics, depth, masks, rgb) in the GT poses;
      // its depth times one scale for the whole sequence: the median over frames and pixels of
      // GT z / its z, the GT z read at the same ray (a crop changes K, not z).
      const recon::ReconInput net = recon::read_recon_input(depth_from);
      std::vector<double> ratio;
      recon::ReconInput mixed;
      mixed.dir = net.dir;
      for (const auto& nf : net.frames) {
        auto it = std::find_if(gt.frames.begin(), gt.frames.end(), [&](const auto& g) { return g.id == nf.id; });
        if (it == gt.frames.end()) continue;
        if (!nf.has_depth()) core::throw_input_error("{}: frame {} has no depth", depth_from.string(), nf.id);
        recon::ReconFrame f = nf;
        f.world_from_cam = it->world_from_cam;
        for (int v = 0; v < nf.camera.height; v += 2)
          for (int u = 0; u < nf.camera.width; u += 2) {
            const size_t p = size_t(v) * nf.camera.width + u;
            if (!(nf.depth[p] > 0) || (nf.has_mask() && !nf.mask[p])) continue;
            const Eigen::Vector2d q = it->camera.project(nf.camera.ray({double(u), double(v)}));
            const long x = std::lround(q.x()), y = std::lround(q.y());
            if (x < 0 || y < 0 || x >= it->camera.width || y >= it->camera.height) continue;
            const float z = it->depth[size_t(y) * it->camera.width + size_t(x)];
            if (z > 0) ratio.push_back(z / nf.depth[p]);
          }
        mixed.frames.push_back(std::move(f));
      }
      if (mixed.frames.size() < 2 || ratio.empty())
        core::throw_input_error("{}: fewer than two frames share ids and valid depth with {}", depth_from.string(),
                                input_dir.string());
      const double k = core::upper_median(std::move(ratio));
      for (auto& f : mixed.frames)
        for (auto& z : f.depth) z *= float(k);
      fmt::print("depth from {}: {} frames, scale {:.4f} to the GT\n", depth_from.string(), mixed.frames.size(), k);
      gt = std::move(mixed);
    }
    std::optional<core::TriangleMesh> gt_mesh;
    if (gt_mesh_path.empty()) gt_mesh_path = input_dir / "gt_mesh" / "ho" / "homesh.obj";
    if (gt_mesh_path != "none") gt_mesh = core::load_mesh(gt_mesh_path);
    const Eigen::Vector3d centre = recon::depth_bounds(gt, 0.0).center();
    nlohmann::json rows = nlohmann::json::array();
    // Scores `est`, refines it, scores again; one table row and one JSON row (`key`: `label`).
    auto run_row = [&](const std::string& label, const nlohmann::json& key, const recon::ReconInput& est,
                       const std::vector<recon::RelativePosePrior>& priors) {
      const Scores before = score(gt, est, gt_mesh ? &*gt_mesh : nullptr, samples);
      recon::PoseRefineReport rep;
      std::vector<core::Rigid3d> refined;
      if (method == "depth") {
        refined = recon::refine_poses_from_depth(est, o, priors, &rep);
      } else {
        // As `host3r recon --method neural` with its defaults (init auto: the TSDF with depth,
        // else the visual hull of the masks).
        recon::ReconInput in = est;
        if (no_depth)
          for (auto& f : in.frames) f.depth.clear();
        const recon::NeuralInitField start = recon::neural_init_field(in, recon::ReconRunOptions{});
        const recon::NeuralResult r = recon::neural_reconstruction(in, start.field, start.box, neural);
        refined = r.world_from_cam;
        rep.seconds = r.stats.seconds_pretrain + r.stats.seconds_train;
      }
      recon::ReconInput after_in = est;
      for (size_t i = 0; i < refined.size(); ++i) after_in.frames[i].world_from_cam = refined[i];
      const Scores after = score(gt, after_in, gt_mesh ? &*gt_mesh : nullptr, samples);
      fmt::print("| {} | {:.2f} -> {:.2f} | {:.2f} -> {:.2f} | {:.1f} -> {:.1f} | {:.1f} -> {:.1f} | {}{} | {:.1f} |\n", label,
                 before.rre, after.rre, 100 * before.rte, 100 * after.rte, before.at5, after.at5, before.fscore,
                 after.fscore, rep.diverged, rep.rejected ? " (rejected: input kept)" : "", rep.seconds);
      std::fflush(stdout);
      nlohmann::json row = key;
      row.update({{"rre_before_deg", before.rre}, {"rre_after_deg", after.rre}, {"rte_before_m", before.rte},
                  {"rte_after_m", after.rte}, {"at5_before", before.at5}, {"at5_after", after.at5},
                  {"fscore_before", before.fscore}, {"fscore_after", after.fscore}, {"diverged", rep.diverged},
                  {"rejected", rep.rejected}, {"seconds", rep.seconds}});
      rows.push_back(row);
    };
    fmt::print("| perturbation deg | RRE before -> after deg | RTE before -> after cm | @5deg5cm before -> after % | "
               "F-score@5mm before -> after % | diverged | refine s |\n|---|---|---|---|---|---|---|\n");
    for (double deg : degrees) {
      recon::ReconInput est = gt;
      core::Rng rng(seed);
      auto axis = [&] { return Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized(); };
      for (auto& f : est.frames) {
        const Eigen::Matrix3d r = core::so3::exp(deg * M_PI / 180 * axis());
        const Eigen::Vector3d t = translation_mm * 1e-3 * axis();
        f.world_from_cam = core::Rigid3d(r, centre - r * centre + t) * f.world_from_cam;
      }
      run_row(fmt::format("{:.0f}", deg), {{"degrees", deg}}, est, {});
    }
    if (!poses_from.empty()) {
      // Start from estimated poses (their own frame and scale): the similarity est->GT of the
      // evaluation (7 numbers for the whole sequence) puts them into the GT's frame and units.
      const auto est_poses = core::read_poses_json(poses_from);
      const eval::SequencePoseResult r = eval::evaluate_poses(frame_poses(gt, nullptr), est_poses);
      recon::ReconInput est = gt;
      for (auto& f : est.frames) {
        auto it = std::find_if(est_poses.begin(), est_poses.end(), [&](const auto& p) { return p.id == f.id; });
        if (it == est_poses.end()) core::throw_input_error("{}: no pose for frame {}", poses_from.string(), f.id);
        const core::Sim3d& s = r.est_to_gt;
        const Eigen::Matrix4d m = it->world_from_cam;
        f.world_from_cam = core::Rigid3d(s.rotation * m.topLeftCorner<3, 3>(),
                                         s.scale * (s.rotation * m.topRightCorner<3, 1>()) + s.translation);
      }
      std::vector<recon::RelativePosePrior> priors;
      if (prior_weight > 0) priors = recon::read_edge_priors(poses_from.parent_path() / "edges.json", est, prior_weight);
      run_row(fmt::format("from {}{}", poses_from.string(), prior_weight > 0 ? fmt::format(" + edges x {}", prior_weight) : ""),
              {{"poses_from", poses_from.string()}, {"prior_weight", prior_weight}}, est, priors);
    }
    if (!out.empty())
      core::write_file_atomic(out, nlohmann::json{{"input", input_dir.string()}, {"depth_from", depth_from.string()},
                                                  {"rounds", o.rounds}, {"neighbours", o.neighbours}, {"method", method},
                                                  {"no_depth", no_depth}, {"iterations", neural.iterations},
                                                  {"anneal_iterations", neural.anneal_iterations},
                                                  {"pose_lr", neural.pose_lr}, {"rows", rows}}
                                       .dump(2));
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_refine: {}\n", e.what());
    return 1;
  }
  return 0;
}
