#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <filesystem>

#include "cli/commands.h"
#include "core/util/check.h"
#include "core/util/log.h"
#include "eval/pose_eval_run.h"
#include "eval/report.h"

namespace host3r::cli {

namespace fs = std::filesystem;

int cmd_eval(int argc, char** argv) {
  CLI::App app{"Evaluate against ground truth with the SHOWMe protocol (shared/spec/evaluation.md)", argv[0]};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off");

  CLI::App* poses = app.add_subcommand("poses", "Rigid pose metrics: RRE/RTE over all frame pairs, detection rate, "
                                                "threshold scores over N^2; writes results.json, report.md, report.html");
  std::vector<std::string> gt, est, names;
  std::string showme_root, est_dir, out, method = "host3r", alignment = "similarity", positions = "camera-centre";
  double first_frame_scale = 0.0;
  poses->add_option("--gt", gt,
                    "GT per sequence: a poses JSON file or a SHOWMe sequence folder (icp_res/%010d/f_trans.txt); "
                    "repeat for several sequences");
  poses->add_option("--est", est, "estimated poses JSON per sequence, in the order of --gt ('-' = no output)");
  poses->add_option("--name", names, "sequence names, in the order of --gt (default: file stem / folder name)");
  poses->add_option("--showme-root", showme_root, "evaluate every sequence of a SHOWMe root ...");
  poses->add_option("--est-dir", est_dir, "... against <est-dir>/<seq>.json or <est-dir>/<seq>/poses.json");
  poses->add_option("--out", out, "output folder")->required();
  poses->add_option("--method", method, "label of the results in the tables");
  poses->add_option("--alignment", alignment, "similarity (the protocol) | first-frame (a named deviation)")
      ->check(CLI::IsMember({"similarity", "first-frame"}));
  poses->add_option("--first-frame-scale", first_frame_scale, "first-frame alignment: fixed scale (<= 0: fitted)");
  poses->add_option("--positions", positions,
                    "camera-centre (the protocol) | script (cam_from_obj translations, as the public script; a named "
                    "deviation)")
      ->check(CLI::IsMember({"camera-centre", "script"}));
  CLI11_PARSE(app, argc, argv);
  core::set_log_level(core::parse_log_level(log_level));

  if (poses->parsed()) {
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
    eval::PoseEvalOptions options;
    options.alignment = alignment == "similarity" ? eval::PoseAlignment::kSimilarity : eval::PoseAlignment::kFirstFrame;
    options.positions =
        positions == "camera-centre" ? eval::PositionSource::kCameraCentre : eval::PositionSource::kCamFromObjTranslation;
    options.first_frame_scale = first_frame_scale;
    const auto report = eval::run_pose_evaluation(inputs, options, method);
    eval::write_report(report, out);
    fmt::print("{}", eval::report_markdown(report));
    fmt::print("\nwrote {}/results.json, report.md, report.html\n", out);
  }
  return 0;
}

}  // namespace host3r::cli
