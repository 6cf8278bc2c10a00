#pragma once
// One pose-evaluation run over one or more sequences, the library function behind
// `host3r eval poses`. Inputs:
//  - GT per sequence: a poses JSON file (pose_file.h), a SHOWMe sequence folder (its
//    icp_res/%010d/f_trans.txt are the GT frames) or a synthetic sequence folder (synthetic.h,
//    its poses.json) or an HO3D sequence folder (ho3d.h, its meta/%04d.pkl object poses);
//  - estimate per sequence: a poses JSON file, or none (the method failed on the sequence:
//    every frame counts as missed).
// Or a whole SHOWMe (or synthetic-sequence) root with an estimate folder holding <seq>.json or <seq>/poses.json.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eval/pose_metrics.h"
#include "eval/report.h"

namespace host3r::eval {

struct PoseSequenceInput {
  std::string name;                                 // empty: GT file stem / folder name
  std::filesystem::path gt;                         // poses JSON or SHOWMe sequence folder
  std::optional<std::filesystem::path> estimate;    // poses JSON; nullopt = no output
};

// GT poses from a poses JSON file or a SHOWMe, synthetic or HO3D sequence folder.
std::vector<core::FramePose> read_gt_poses(const std::filesystem::path& gt);

// Pairs every sequence of a SHOWMe root with <est_dir>/<seq>.json or <est_dir>/<seq>/poses.json
// (nullopt when neither exists).
std::vector<PoseSequenceInput> showme_root_inputs(const std::filesystem::path& showme_root,
                                                  const std::filesystem::path& est_dir);

// Evaluates every sequence and returns the report (not yet written).
EvalReport run_pose_evaluation(const std::vector<PoseSequenceInput>& inputs, const PoseEvalOptions& options,
                               const std::string& method);

}  // namespace host3r::eval
