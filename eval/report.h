#pragma once
// Evaluation outputs: a JSON file with every value under a clear name, a Markdown report with
// tables shaped like the paper's Tab. 1 (poses) and Tab. 2 (reconstruction), and a
// self-contained HTML report with inline SVG plots (per-frame errors, error CDFs, threshold
// curves, camera trajectories GT vs estimate from two sides, reconstruction points coloured
// by error). Reference rows quoted from the paper (via evaluation.md) are labelled as such.
// All files are written atomically.
//
// JSON layout (units in the key names; NaN is written as null):
//   {"format": "host3r.eval", "version": 1, "protocol": ..., "method": ...,
//    "deviations": [...], "notes": [...],
//    "pose": {"options": {...}, "aggregate": {...}, "sequences": [{...}]},
//    "reconstruction": {"options": {...}, "aggregate": {...}, "sequences": [{...}]},
//    "reference": {"pose": [...], "reconstruction": [...]}}
// "pose"/"reconstruction" are present when evaluated.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eval/pose_metrics.h"
#include "eval/recon_metrics.h"

namespace host3r::eval {

struct EvalReport {
  std::string method = "host3r";  // the label of our rows in the tables
  std::optional<PoseEvalOptions> pose_options;
  std::vector<SequencePoseResult> poses;
  std::optional<ReconEvalOptions> recon_options;
  std::vector<ReconResult> recons;
};

// Reference numbers on SHOWMe quoted from the paper (evaluation.md). NaN = not quoted.
struct ReferencePoseRow {
  const char* method;
  double rre_deg, trans_err, detection_percent, at15_percent, at30_percent;
};
struct ReferenceReconRow {
  const char* method;
  double accuracy_cm, completion_cm, fscore_percent;
};
const std::vector<ReferencePoseRow>& showme_reference_pose_rows();
const std::vector<ReferenceReconRow>& showme_reference_recon_rows();

nlohmann::json report_json(const EvalReport& report);
std::string report_markdown(const EvalReport& report);
std::string report_html(const EvalReport& report);

// Writes <dir>/results.json, <dir>/report.md and <dir>/report.html.
void write_report(const EvalReport& report, const std::filesystem::path& dir);

}  // namespace host3r::eval
