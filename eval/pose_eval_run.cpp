#include "eval/pose_eval_run.h"

#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/log.h"
#include "eval/ho3d.h"
#include "eval/synthetic.h"

namespace host3r::eval {

namespace fs = std::filesystem;

std::vector<core::FramePose> read_gt_poses(const fs::path& gt) {
  core::require_exists(gt, "GT poses");
  if (fs::is_directory(gt)) {
    if (is_ho3d_sequence(gt) && !is_synthetic_sequence(gt)) return read_ho3d_gt_poses(gt);
    auto seq = read_gt_sequence(gt);
    if (seq.gt_poses.empty()) core::throw_input_error("{}: no icp_res/%010d/f_trans.txt GT poses", gt.string());
    return std::move(seq.gt_poses);
  }
  return core::read_poses_json(gt);
}

std::vector<PoseSequenceInput> showme_root_inputs(const fs::path& showme_root, const fs::path& est_dir) {
  core::require_exists(est_dir, "estimate folder");
  std::vector<PoseSequenceInput> inputs;
  for (const auto& name : list_gt_sequences(showme_root)) {
    PoseSequenceInput in{name, showme_root / name, std::nullopt};
    for (const fs::path& candidate : {est_dir / (name + ".json"), est_dir / name / "poses.json"}) {
      if (fs::exists(candidate)) {
        in.estimate = candidate;
        break;
      }
    }
    inputs.push_back(std::move(in));
  }
  if (inputs.empty()) core::throw_input_error("{}: no SHOWMe sequence folders inside", showme_root.string());
  return inputs;
}

EvalReport run_pose_evaluation(const std::vector<PoseSequenceInput>& inputs, const PoseEvalOptions& options,
                               const std::string& method) {
  options.check();
  if (inputs.empty()) core::throw_input_error("pose evaluation: no sequence given");
  EvalReport report;
  report.method = method;
  report.pose_options = options;
  for (const auto& in : inputs) {
    const std::string name = !in.name.empty() ? in.name
                             : fs::is_directory(in.gt) ? in.gt.filename().string()
                                                       : in.gt.stem().string();
    const auto gt = read_gt_poses(in.gt);
    std::vector<core::FramePose> est;
    if (in.estimate) {
      est = core::read_poses_json(*in.estimate);
    } else {
      HOST3R_LOG_WARN("{}: no estimate, every frame counts as missed", name);
    }
    report.poses.push_back(evaluate_poses(gt, est, options, name));
    const auto& r = report.poses.back();
    HOST3R_LOG_INFO("{}: {}/{} frames, RRE {:.2f} deg, RTE {:.3f} m", name, r.num_recovered, r.num_gt_frames,
                    r.rre_mean_deg, r.rte_mean_m);
  }
  return report;
}

}  // namespace host3r::eval
