#include "eval/recon_eval_run.h"

#include <nlohmann/json.hpp>

#include "core/io/json.h"
#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/log.h"
#include "eval/showme.h"

namespace host3r::eval {

namespace fs = std::filesystem;
using nlohmann::json;

std::map<std::string, core::Sim3d> read_pose_similarities(const fs::path& results_json) {
  const json j = core::read_json_file(results_json);
  if (!j.contains("pose") || !j["pose"].contains("sequences")) {
    core::throw_input_error("{}: no 'pose.sequences' (expected a results.json of 'host3r eval poses')",
                            results_json.string());
  }
  std::map<std::string, core::Sim3d> out;
  for (const auto& s : j["pose"]["sequences"]) {
    const std::string name = s.value("name", "");
    if (!s.contains("est_to_gt_similarity") || s.value("num_recovered_frames", 0) == 0) continue;
    const auto& sim = s["est_to_gt_similarity"];
    try {
      core::Sim3d t;
      t.scale = sim.at("scale").get<double>();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) t.rotation(r, c) = sim.at("rotation").at(r).at(c).get<double>();
        t.translation[r] = sim.at("translation_m").at(r).get<double>();
      }
      if (!(t.scale > 0)) core::throw_input_error("scale {} is not positive", t.scale);
      out[name] = t;
    } catch (const json::exception& e) {
      core::throw_input_error("{}: sequence '{}': malformed est_to_gt_similarity ({})", results_json.string(), name,
                              e.what());
    }
  }
  return out;
}

std::optional<fs::path> find_sequence_mesh(const fs::path& dir, const std::string& name) {
  for (const char* ext : {".ply", ".obj", ".glb", ".off", ".stl"}) {
    if (fs::exists(dir / (name + ext))) return dir / (name + ext);
  }
  for (const char* f : {"mesh.ply", "mesh.obj"}) {
    if (fs::exists(dir / name / f)) return dir / name / f;
  }
  return std::nullopt;
}

void run_recon_evaluation(const std::vector<ReconSequenceInput>& inputs, const ReconEvalOptions& options,
                          const std::map<std::string, core::Sim3d>& pred_to_gt, EvalReport& report) {
  options.check();
  if (inputs.empty()) core::throw_input_error("reconstruction evaluation: no sequence given");
  report.recon_options = options;
  for (const auto& in : inputs) {
    if (!in.pred_mesh) {
      HOST3R_LOG_WARN("{}: no predicted mesh", in.name);
      report.recons.push_back(missing_reconstruction(in.name));
      continue;
    }
    core::TriangleMesh gt = core::load_mesh(in.gt_mesh);
    if (in.gt_showme_units) {
      const double s = showme_rescale_mesh(gt);
      if (s != 1.0) HOST3R_LOG_INFO("{}: GT mesh rescaled by {} (mm -> m)", in.name, s);
    }
    const core::TriangleMesh pred = core::load_mesh(*in.pred_mesh);
    ReconEvalOptions o = options;
    const auto it = pred_to_gt.find(in.name);
    if (it != pred_to_gt.end()) o.pred_to_gt = it->second;
    report.recons.push_back(evaluate_reconstruction(pred, gt, o, in.name));
    const auto& r = report.recons.back();
    HOST3R_LOG_INFO("{}: accuracy {:.3f} cm, completion {:.3f} cm, F-score@5mm {:.1f}%", in.name, r.accuracy_cm,
                    r.completion_cm, r.fscore_percent);
  }
}

}  // namespace host3r::eval
