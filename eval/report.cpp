#include "eval/report.h"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "core/util/fs.h"
#include "core/util/svg_plot.h"
#include "core/util/stats.h"

namespace host3r::eval {

using nlohmann::json;

namespace {

constexpr const char* kProtocol =
    "SHOWMe benchmark protocol (Swamy et al., ICCV Workshops 2023), as implemented and documented in host3r's "
    "eval/README.md";
constexpr const char* kReferenceLabel = "reference, quoted from the paper";

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string cell(double v, int decimals) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : "–"; }

json matrix_json(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

json vec_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json thresholds_json(const std::vector<ThresholdScore>& ts) {
  json a = json::array();
  for (const auto& t : ts) {
    a.push_back({{"deg", t.threshold.deg}, {"m", t.threshold.m}, {"score_percent", t.score_percent},
                 {"rre_only_percent", t.rre_percent}, {"rte_only_percent", t.rte_percent}, {"pairs", t.pairs}});
  }
  return a;
}

double score_at(const std::vector<ThresholdScore>& ts, double deg, double m) {
  for (const auto& t : ts) {
    if (t.threshold.deg == deg && t.threshold.m == m) return t.score_percent;
  }
  return core::kNaN;
}

json curve_json(const std::vector<std::pair<double, double>>& c) {
  json a = json::array();
  for (const auto& [d, s] : c) a.push_back({{"deg_and_cm", d}, {"score_percent", s}});
  return a;
}

json pose_options_json(const PoseEvalOptions& o) {
  json t = json::array();
  for (const auto& th : o.thresholds) t.push_back({{"deg", th.deg}, {"m", th.m}});
  return {{"alignment", o.alignment == PoseAlignment::kSimilarity ? "similarity_umeyama_with_scale" : "first_frame"},
          {"positions", o.positions == PositionSource::kCameraCentre ? "camera_centre_world_from_cam_translation"
                                                                     : "cam_from_obj_translation_public_script"},
          {"first_frame_scale", o.first_frame_scale},
          {"thresholds", t},
          {"curve_max_deg", o.curve_max_deg}};
}

json recon_options_json(const ReconEvalOptions& o) {
  json j = {{"icp", o.icp},
            {"icp_max_correspondence_distance_m", o.icp_options.max_correspondence_distance},
            {"icp_max_iterations", o.icp_options.max_iterations},
            {"crop_scale", o.crop_scale},
            {"num_samples", o.num_samples},
            {"threshold_m", o.threshold_m},
            {"normal_consistency", o.normal_consistency},
            {"seed", o.seed}};
  if (o.pred_to_gt) j["pred_to_gt"] = {{"scale", o.pred_to_gt->scale}, {"rotation", matrix_json(o.pred_to_gt->rotation)},
                                       {"translation", vec_json(o.pred_to_gt->translation)}};
  return j;
}

json pose_sequence_json(const SequencePoseResult& s) {
  json frames = json::array();
  for (size_t i = 0; i < s.recovered_ids.size(); ++i) {
    frames.push_back({{"id", s.recovered_ids[i]}, {"rre_mean_deg", s.frame_rre_mean_deg[i]},
                      {"rte_mean_m", s.frame_rte_mean_m[i]}, {"abs_trans_err_m", s.frame_abs_trans_m[i]},
                      {"abs_rot_err_deg", s.frame_abs_rot_deg[i]},
                      {"gt_position_m", vec_json(s.gt_positions[i])},
                      {"est_position_aligned_m", vec_json(s.est_positions_aligned[i])}});
  }
  return {{"name", s.name},
          {"num_gt_frames", s.num_gt_frames},
          {"num_recovered_frames", s.num_recovered},
          {"num_est_frames_without_gt", s.num_est_without_gt},
          {"detection_rate_percent", s.detection_rate_percent},
          {"rre_mean_deg", num(s.rre_mean_deg)},
          {"rre_median_deg", num(s.rre_median_deg)},
          {"rte_mean_m", num(s.rte_mean_m)},
          {"rte_median_m", num(s.rte_median_m)},
          {"abs_trans_err_mean_m", num(s.abs_trans_mean_m)},
          {"abs_trans_err_median_m", num(s.abs_trans_median_m)},
          {"abs_rot_err_mean_deg", num(s.abs_rot_mean_deg)},
          {"abs_rot_err_median_deg", num(s.abs_rot_median_deg)},
          {"score_at_15deg_15cm_percent", num(score_at(s.thresholds, 15, 0.15))},
          {"score_at_30deg_30cm_percent", num(score_at(s.thresholds, 30, 0.30))},
          {"thresholds", thresholds_json(s.thresholds)},
          {"threshold_curve", curve_json(s.threshold_curve)},
          {"rre_histogram_1deg", s.rre_histogram},
          {"rte_histogram_1cm", s.rte_histogram},
          {"est_to_gt_similarity", {{"scale", s.est_to_gt.scale}, {"rotation", matrix_json(s.est_to_gt.rotation)},
                                    {"translation_m", vec_json(s.est_to_gt.translation)}}},
          {"missing_frame_ids", s.missing_ids},
          {"frames", frames},
          {"deviations", s.deviations},
          {"notes", s.notes}};
}

json recon_sequence_json(const ReconResult& r) {
  json j = {{"name", r.name}, {"has_mesh", r.has_mesh}};
  if (!r.has_mesh) return j;
  j.update({{"accuracy_cm", num(r.accuracy_cm)},
            {"completion_cm", num(r.completion_cm)},
            {"completion_ratio_5mm_percent", num(r.completion_ratio_percent)},
            {"precision_5mm_percent", num(r.precision_percent)},
            {"fscore_5mm_percent", num(r.fscore_percent)},
            {"normal_accuracy_percent", num(r.normal_accuracy_percent)},
            {"normal_completion_percent", num(r.normal_completion_percent)},
            {"normal_consistency_percent", num(r.normal_consistency_percent)},
            {"pred_faces", r.pred_faces},
            {"pred_faces_after_crop", r.pred_faces_after_crop},
            {"pred_samples", r.pred_samples},
            {"gt_samples", r.gt_samples},
            {"gt_oriented_box", {{"center_m", vec_json(r.gt_box.center)}, {"axes_columns", matrix_json(r.gt_box.axes)},
                                 {"extents_m", vec_json(r.gt_box.extents)}}},
            {"deviations", r.deviations},
            {"notes", r.notes}});
  if (r.icp_applied) {
    json t = json::array();
    for (int row = 0; row < 4; ++row) {
      t.push_back({r.icp.target_from_source(row, 0), r.icp.target_from_source(row, 1), r.icp.target_from_source(row, 2),
                   r.icp.target_from_source(row, 3)});
    }
    j["icp"] = {{"gt_from_pred", t}, {"fitness", r.icp.fitness}, {"inlier_rmse_m", r.icp.inlier_rmse},
                {"iterations", r.icp.iterations}};
  }
  return j;
}

struct Aggregates {
  std::optional<AggregatePoseResult> pose;
  std::optional<AggregateReconResult> recon;
};

Aggregates aggregates(const EvalReport& r) {
  Aggregates a;
  if (!r.poses.empty()) a.pose = aggregate_poses(r.poses);
  if (!r.recons.empty()) a.recon = aggregate_reconstructions(r.recons);
  return a;
}

std::vector<std::string> all_deviations(const Aggregates& a) {
  std::set<std::string> d;
  if (a.pose) d.insert(a.pose->deviations.begin(), a.pose->deviations.end());
  if (a.recon) d.insert(a.recon->deviations.begin(), a.recon->deviations.end());
  return {d.begin(), d.end()};
}

std::vector<std::string> all_notes(const EvalReport& r) {
  std::set<std::string> n;
  for (const auto& s : r.poses) n.insert(s.notes.begin(), s.notes.end());
  for (const auto& s : r.recons) n.insert(s.notes.begin(), s.notes.end());
  if (!r.poses.empty()) {
    n.insert("'Trans. err' in the pose table is the mean relative translation error (RTE, m); the absolute "
             "error after alignment is reported separately");
  }
  if (!r.recons.empty()) {
    n.insert(public_script_key_note());
    n.insert("reconstruction means are over sequences with a mesh; the reconstruction rate counts the others");
  }
  return {n.begin(), n.end()};
}

}  // namespace

const std::vector<ReferencePoseRow>& showme_reference_pose_rows() {
  static const std::vector<ReferencePoseRow> rows = {
      {"DOPE + fixed hand", 28.9, 0.23, 99.0, 30.2, 69.1},
      {"COLMAP", 15.9, 0.06, 78.3, 59.5, 67.2},
      {"SHOWMe", 20.9, 0.12, 100.0, 46.0, 80.0},
      {"HOSt3R", 18.2, 0.08, 100.0, 50.5, 86.3},
  };
  return rows;
}

const std::vector<ReferenceReconRow>& showme_reference_recon_rows() {
  static const std::vector<ReferenceReconRow> rows = {
      {"GT poses + HHOR", core::kNaN, core::kNaN, 82.3},
      {"COLMAP + HHOR", core::kNaN, core::kNaN, 41.3},
      {"SHOWMe + HHOR", core::kNaN, core::kNaN, 55.6},
      {"HOSt3R + HHOR", 0.58, 0.59, 56.4},
  };
  return rows;
}

json report_json(const EvalReport& report) {
  const Aggregates agg = aggregates(report);
  json j = {{"format", "host3r.eval"}, {"version", 1}, {"protocol", kProtocol}, {"method", report.method},
            {"deviations", all_deviations(agg)}, {"notes", all_notes(report)}};
  if (agg.pose) {
    const auto& a = *agg.pose;
    json seqs = json::array();
    for (const auto& s : report.poses) seqs.push_back(pose_sequence_json(s));
    j["pose"] = {{"options", report.pose_options ? pose_options_json(*report.pose_options) : json(nullptr)},
                 {"aggregate",
                  {{"num_sequences", a.num_sequences},
                   {"num_sequences_with_poses", a.num_sequences_with_poses},
                   {"detection_rate_percent", num(a.detection_rate_percent)},
                   {"rre_mean_deg", num(a.rre_mean_deg)},
                   {"rte_mean_m", num(a.rte_mean_m)},
                   {"abs_trans_err_mean_m", num(a.abs_trans_mean_m)},
                   {"abs_rot_err_mean_deg", num(a.abs_rot_mean_deg)},
                   {"score_at_15deg_15cm_percent", num(score_at(a.thresholds, 15, 0.15))},
                   {"score_at_30deg_30cm_percent", num(score_at(a.thresholds, 30, 0.30))},
                   {"thresholds", thresholds_json(a.thresholds)},
                   {"threshold_curve", curve_json(a.threshold_curve)},
                   {"deviations", a.deviations}}},
                 {"sequences", seqs}};
  }
  if (agg.recon) {
    const auto& a = *agg.recon;
    json seqs = json::array();
    for (const auto& s : report.recons) seqs.push_back(recon_sequence_json(s));
    j["reconstruction"] = {
        {"options", report.recon_options ? recon_options_json(*report.recon_options) : json(nullptr)},
        {"aggregate",
         {{"num_sequences", a.num_sequences},
          {"num_sequences_with_mesh", a.num_with_mesh},
          {"reconstruction_rate_percent", num(a.reconstruction_rate_percent)},
          {"accuracy_cm", num(a.accuracy_cm)},
          {"completion_cm", num(a.completion_cm)},
          {"completion_ratio_5mm_percent", num(a.completion_ratio_percent)},
          {"precision_5mm_percent", num(a.precision_percent)},
          {"fscore_5mm_percent", num(a.fscore_percent)},
          {"normal_consistency_percent", num(a.normal_consistency_percent)},
          {"deviations", a.deviations}}},
        {"sequences", seqs}};
  }
  json ref_pose = json::array(), ref_recon = json::array();
  for (const auto& r : showme_reference_pose_rows()) {
    ref_pose.push_back({{"method", r.method}, {"rre_mean_deg", r.rre_deg}, {"trans_err", r.trans_err},
                        {"detection_rate_percent", r.detection_percent}, {"score_at_15deg_15cm_percent", r.at15_percent},
                        {"score_at_30deg_30cm_percent", r.at30_percent}});
  }
  for (const auto& r : showme_reference_recon_rows()) {
    ref_recon.push_back({{"method", r.method}, {"accuracy_cm", num(r.accuracy_cm)}, {"completion_cm", num(r.completion_cm)},
                         {"fscore_5mm_percent", r.fscore_percent}});
  }
  j["reference"] = {{"source", "quoted from the HOSt3R paper's SHOWMe tables (not recomputed)"},
                    {"pose", ref_pose},
                    {"reconstruction", ref_recon}};
  return j;
}

namespace {

std::string pose_table(const EvalReport& r, const AggregatePoseResult& a) {
  std::string md =
      "| Method | Rot. err (deg) | Trans. err (m) | Det. (%) | @15cm&15° (%) | @30cm&30° (%) |\n"
      "|---|---:|---:|---:|---:|---:|\n";
  for (const auto& ref : showme_reference_pose_rows()) {
    md += fmt::format("| {} ({}) | {} | {} | {} | {} | {} |\n", ref.method, kReferenceLabel, cell(ref.rre_deg, 1),
                      cell(ref.trans_err, 2), cell(ref.detection_percent, 1), cell(ref.at15_percent, 1),
                      cell(ref.at30_percent, 1));
  }
  md += fmt::format("| **{}** (this run, {} sequences) | {} | {} | {} | {} | {} |\n", r.method, a.num_sequences,
                    cell(a.rre_mean_deg, 1), cell(a.rte_mean_m, 2), cell(a.detection_rate_percent, 1),
                    cell(score_at(a.thresholds, 15, 0.15), 1), cell(score_at(a.thresholds, 30, 0.30), 1));
  return md;
}

std::string pose_sequence_table(const std::vector<SequencePoseResult>& seqs) {
  std::string md = "| Sequence | N | M | Det. (%) | RRE mean (deg) | RRE median (deg) | RTE mean (m) | Abs. trans. err (m) | Abs. rot. err (deg)";
  std::string sep = "|---|---:|---:|---:|---:|---:|---:|---:|---:";
  if (!seqs.empty()) {
    for (const auto& t : seqs[0].thresholds) {
      md += fmt::format(" | @{:g}cm&{:g}° (%)", t.threshold.m * 100, t.threshold.deg);
      sep += "|---:";
    }
  }
  md += " |\n" + sep + "|\n";
  for (const auto& s : seqs) {
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {}", s.name, s.num_gt_frames, s.num_recovered,
                      cell(s.detection_rate_percent, 1), cell(s.rre_mean_deg, 2), cell(s.rre_median_deg, 2),
                      cell(s.rte_mean_m, 3), cell(s.abs_trans_mean_m, 3), cell(s.abs_rot_mean_deg, 2));
    for (const auto& t : s.thresholds) md += " | " + cell(t.score_percent, 1);
    md += " |\n";
  }
  return md;
}

std::string recon_table(const EvalReport& r, const AggregateReconResult& a) {
  std::string md =
      "| Method | Accuracy (cm) | Completion (cm) | Completion ratio @5mm (%) | Precision @5mm (%) | F-score@5mm (%) | "
      "Normal consistency (%) | Recon. rate (%) |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& ref : showme_reference_recon_rows()) {
    md += fmt::format("| {} ({}) | {} | {} | – | – | {} | – | – |\n", ref.method, kReferenceLabel, cell(ref.accuracy_cm, 2),
                      cell(ref.completion_cm, 2), cell(ref.fscore_percent, 1));
  }
  md += fmt::format("| **{}** (this run, {} sequences) | {} | {} | {} | {} | {} | {} | {} |\n", r.method, a.num_sequences,
                    cell(a.accuracy_cm, 2), cell(a.completion_cm, 2), cell(a.completion_ratio_percent, 1),
                    cell(a.precision_percent, 1), cell(a.fscore_percent, 1), cell(a.normal_consistency_percent, 1),
                    cell(a.reconstruction_rate_percent, 1));
  return md;
}

std::string recon_sequence_table(const std::vector<ReconResult>& seqs) {
  std::string md =
      "| Sequence | Mesh | Accuracy (cm) | Completion (cm) | Completion ratio (%) | Precision (%) | F-score@5mm (%) | "
      "Normal consistency (%) | Faces kept by crop |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& s : seqs) {
    if (!s.has_mesh) {
      md += fmt::format("| {} | none | – | – | – | – | – | – | – |\n", s.name);
      continue;
    }
    md += fmt::format("| {} | yes | {} | {} | {} | {} | {} | {} | {}/{} |\n", s.name, cell(s.accuracy_cm, 3),
                      cell(s.completion_cm, 3), cell(s.completion_ratio_percent, 1), cell(s.precision_percent, 1),
                      cell(s.fscore_percent, 1), cell(s.normal_consistency_percent, 1), s.pred_faces_after_crop,
                      s.pred_faces);
  }
  return md;
}

std::string bullet_list(const std::vector<std::string>& items, const std::string& none) {
  if (items.empty()) return "- " + none + "\n";
  std::string md;
  for (const auto& i : items) md += "- " + i + "\n";
  return md;
}

}  // namespace

std::string report_markdown(const EvalReport& report) {
  const Aggregates agg = aggregates(report);
  std::string md = fmt::format("# Evaluation: {}\n\nProtocol: {}.\n\n## Deviations from the protocol\n\n", report.method,
                               kProtocol);
  md += bullet_list(all_deviations(agg), "none");
  md += "\n## Notes\n\n" + bullet_list(all_notes(report), "none");
  if (agg.pose) {
    md += "\n## Rigid transformation (pose) evaluation (shaped like Tab. 1)\n\n" + pose_table(report, *agg.pose);
    md += "\n### Per sequence\n\n" + pose_sequence_table(report.poses);
  }
  if (agg.recon) {
    md += "\n## Reconstruction evaluation (shaped like Tab. 2)\n\n" + recon_table(report, *agg.recon);
    md += "\n### Per sequence\n\n" + recon_sequence_table(report.recons);
  }
  return md;
}

namespace {

// Minimal Markdown-table to HTML-table conversion for the tables this file generates.
std::string md_table_to_html(const std::string& md) {
  // Inside a scrolling box: a wide per-sequence table scrolls within the page instead of being
  // cut at the window edge.
  std::string html = "<div class=\"table-wrap\"><table>\n";
  size_t pos = 0;
  int row = 0;
  while (pos < md.size()) {
    const size_t end = md.find('\n', pos);
    const std::string line = md.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    pos = end == std::string::npos ? md.size() : end + 1;
    if (line.size() < 2 || line[0] != '|') continue;
    if (row++ == 1) continue;  // the |---| separator
    const char* tag = row == 1 ? "th" : "td";
    html += "<tr>";
    size_t c = 1;
    while (c < line.size()) {
      const size_t next = line.find('|', c);
      if (next == std::string::npos) break;
      std::string text = line.substr(c, next - c);
      while (!text.empty() && text.front() == ' ') text.erase(0, 1);
      while (!text.empty() && text.back() == ' ') text.pop_back();
      std::string esc = core::html_escape(text);
      if (esc.starts_with("**")) {
        const size_t close = esc.find("**", 2);
        if (close != std::string::npos) esc = "<b>" + esc.substr(2, close - 2) + "</b>" + esc.substr(close + 2);
      }
      const bool reference = esc.find(kReferenceLabel) != std::string::npos;
      html += fmt::format("<{}{}>{}</{}>", tag, reference ? " class=\"ref\"" : "", esc, tag);
      c = next + 1;
    }
    html += "</tr>\n";
  }
  return html + "</table></div>\n";
}

std::string cdf_plot(const std::string& id, const std::string& title, const std::string& xlabel,
                     const std::vector<int64_t>& hist, double bin_width) {
  core::PlotSpec p;
  p.id = id;
  p.title = title;
  p.x_label = xlabel;
  p.y_label = "pairs below (%)";
  p.y_range = std::make_pair(0.0, 100.0);
  core::PlotSeries s;
  s.color = "#1f77b4";
  double total = 0;
  for (int64_t h : hist) total += static_cast<double>(h);
  double acc = 0;
  s.x.push_back(0);
  s.y.push_back(0);
  for (size_t i = 0; i < hist.size(); ++i) {
    acc += static_cast<double>(hist[i]);
    s.x.push_back(static_cast<double>(i + 1) * bin_width);
    s.y.push_back(total > 0 ? 100.0 * acc / total : 0.0);
  }
  p.series.push_back(std::move(s));
  return core::svg_plot(p);
}

std::string curve_plot(const std::string& id, const std::string& title, const std::vector<std::pair<double, double>>& c) {
  core::PlotSpec p;
  p.id = id;
  p.title = title;
  p.x_label = "threshold d (RRE < d deg and RTE < d cm)";
  p.y_label = "score over N² pairs (%)";
  p.y_range = std::make_pair(0.0, 100.0);
  core::PlotSeries s;
  s.color = "#d62728";
  for (const auto& [d, v] : c) s.x.push_back(d), s.y.push_back(v);
  p.series.push_back(std::move(s));
  return core::svg_plot(p);
}

std::string trajectory_plot(const std::string& id, const SequencePoseResult& s, int a, int b, const char* view) {
  core::PlotSpec p;
  p.id = id;
  p.title = fmt::format("camera positions, {} view", view);
  const char* axis[3] = {"x (m)", "y (m)", "z (m)"};
  p.x_label = axis[a];
  p.y_label = axis[b];
  p.equal_aspect = true;
  core::PlotSeries gt{"GT", "#2ca02c", {}, {}};
  core::PlotSeries est{"estimate (aligned)", "#d62728", {}, {}};
  for (size_t i = 0; i < s.gt_positions.size(); ++i) {
    gt.x.push_back(s.gt_positions[i][a]);
    gt.y.push_back(s.gt_positions[i][b]);
    est.x.push_back(s.est_positions_aligned[i][a]);
    est.y.push_back(s.est_positions_aligned[i][b]);
  }
  p.series = {gt, est};
  return core::svg_plot(p);
}

std::string per_frame_plot(const std::string& id, const SequencePoseResult& s) {
  core::PlotSpec p;
  p.id = id;
  p.title = "per-frame errors";
  p.x_label = "frame id";
  p.y_label = "deg / cm";
  core::PlotSeries rre{"mean RRE to all frames (deg)", "#1f77b4", {}, {}};
  core::PlotSeries ate{"abs. translation error (cm)", "#ff7f0e", {}, {}};
  core::PlotSeries are{"abs. rotation error (deg)", "#2ca02c", {}, {}};
  for (size_t i = 0; i < s.recovered_ids.size(); ++i) {
    // Break the lines across missing frames.
    if (i > 0 && s.recovered_ids[i] != s.recovered_ids[i - 1] + 1) {
      for (auto* ser : {&rre, &ate, &are}) ser->x.push_back(core::kNaN), ser->y.push_back(core::kNaN);
    }
    rre.x.push_back(static_cast<double>(s.recovered_ids[i]));
    rre.y.push_back(s.frame_rre_mean_deg[i]);
    ate.x.push_back(static_cast<double>(s.recovered_ids[i]));
    ate.y.push_back(100.0 * s.frame_abs_trans_m[i]);
    are.x.push_back(static_cast<double>(s.recovered_ids[i]));
    are.y.push_back(s.frame_abs_rot_deg[i]);
  }
  p.series = {rre, ate, are};
  return core::svg_plot(p);
}

std::string error_points_plot(const std::string& id, const std::string& title, const std::vector<Eigen::Vector3d>& pts,
                              const std::vector<double>& dist, double clamp_m, int a, int b) {
  core::PlotSpec p;
  p.id = id;
  p.title = title;
  const char* axis[3] = {"box x (m)", "box y (m)", "box z (m)"};
  p.x_label = axis[a];
  p.y_label = axis[b];
  p.equal_aspect = true;
  core::PlotSeries s;
  s.points = true;
  s.point_radius = 1.2;
  for (size_t i = 0; i < pts.size(); ++i) {
    s.x.push_back(pts[i][a]);
    s.y.push_back(pts[i][b]);
    s.point_colors.push_back(core::error_color(dist[i] / clamp_m));
  }
  p.series.push_back(std::move(s));
  return core::svg_plot(p);
}

// An orthographic view of an error mesh along the third axis (looking from its + side),
// faces drawn far to near (painter's algorithm), filled with the error colour of their mean
// vertex distance, darkened by the angle to the view direction.
std::string error_mesh_svg(const std::string& title, const ErrorMesh& m, double clamp_m, int a, int b) {
  const int c = 3 - a - b;
  const int w = 460, h = 320, pad = 24;
  Eigen::Vector2d lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& v : m.vertices) {
    lo = lo.cwiseMin(Eigen::Vector2d(v[a], v[b]));
    hi = hi.cwiseMax(Eigen::Vector2d(v[a], v[b]));
  }
  const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-9});
  const double scale = std::min((w - 2.0 * pad) / span, (h - 2.0 * pad - 16) / span);
  const Eigen::Vector2d mid = 0.5 * (lo + hi);
  auto px = [&](const Eigen::Vector3d& v) {
    return Eigen::Vector2d(w / 2.0 + (v[a] - mid.x()) * scale, (h + 16) / 2.0 - (v[b] - mid.y()) * scale);
  };
  std::vector<std::pair<double, size_t>> order;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const auto& t = m.faces[f];
    order.emplace_back(m.vertices[size_t(t[0])][c] + m.vertices[size_t(t[1])][c] + m.vertices[size_t(t[2])][c], f);
  }
  std::sort(order.begin(), order.end());
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" font-size=\"11\">\n"
      "<text x=\"{}\" y=\"14\" text-anchor=\"middle\" font-size=\"12\">{}</text>\n",
      w, h, w, h, w / 2, core::html_escape(title));
  for (const auto& [depth, f] : order) {
    const auto& t = m.faces[f];
    const Eigen::Vector3d& p0 = m.vertices[size_t(t[0])];
    const Eigen::Vector3d& p1 = m.vertices[size_t(t[1])];
    const Eigen::Vector3d& p2 = m.vertices[size_t(t[2])];
    const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
    const double shade = n.norm() > 0 ? 0.35 + 0.65 * std::abs(n[c]) / n.norm() : 0.35;
    const double err = (m.vertex_dist_m[size_t(t[0])] + m.vertex_dist_m[size_t(t[1])] + m.vertex_dist_m[size_t(t[2])]) / 3.0;
    const std::string hex = core::error_color(err / clamp_m);
    const auto channel = [&](int k) {
      return static_cast<int>(std::lround(shade * std::stoi(hex.substr(size_t(1 + 2 * k), 2), nullptr, 16)));
    };
    const Eigen::Vector2d q0 = px(p0), q1 = px(p1), q2 = px(p2);
    out += fmt::format("<polygon points=\"{:.1f},{:.1f} {:.1f},{:.1f} {:.1f},{:.1f}\" fill=\"#{:02x}{:02x}{:02x}\"/>",
                       q0.x(), q0.y(), q1.x(), q1.y(), q2.x(), q2.y(), channel(0), channel(1), channel(2));
  }
  const char* axis = "xyz";
  out += fmt::format("\n<text x=\"6\" y=\"{}\" fill=\"#555\">box {} right, {} up; {} of {} faces</text>\n</svg>\n",
                     h - 6, axis[a], axis[b], m.faces.size(), m.faces_total);
  return out;
}

}  // namespace

std::string report_html(const EvalReport& report) {
  const Aggregates agg = aggregates(report);
  std::string h = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>host3r evaluation: {}</title>\n"
      "<style>body{{font-family:sans-serif;margin:24px;max-width:1500px}}table{{border-collapse:collapse;margin:8px 0}}"
      "td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}td:first-child,th:first-child{{text-align:left}}"
      "td.ref{{color:#666;font-style:italic}}.plots{{display:flex;flex-wrap:wrap;gap:8px}}"
      "h3{{margin-top:28px}}.table-wrap{{overflow-x:auto;max-width:100%}}</style></head><body>\n<h1>Evaluation: {}</h1>\n<p>Protocol: {}.</p>\n",
      core::html_escape(report.method), core::html_escape(report.method), kProtocol);
  auto list = [](const std::vector<std::string>& items) {
    std::string s = "<ul>";
    if (items.empty()) s += "<li>none</li>";
    for (const auto& i : items) s += "<li>" + core::html_escape(i) + "</li>";
    return s + "</ul>\n";
  };
  h += "<h2>Deviations from the protocol</h2>\n" + list(all_deviations(agg));
  h += "<h2>Notes</h2>\n" + list(all_notes(report));
  if (agg.pose) {
    h += "<h2>Rigid transformation (pose) evaluation (shaped like Tab. 1)</h2>\n" + md_table_to_html(pose_table(report, *agg.pose));
    h += "<div class=\"plots\">" + curve_plot("agg-curve", "threshold curve, mean over sequences", agg.pose->threshold_curve) + "</div>\n";
    h += "<h3>Per sequence</h3>\n" + md_table_to_html(pose_sequence_table(report.poses));
    int k = 0;
    for (const auto& s : report.poses) {
      const std::string p = fmt::format("pose{}", k++);
      h += "<h3>" + core::html_escape(s.name) + "</h3>\n<div class=\"plots\">";
      if (s.num_recovered > 0) {
        h += per_frame_plot(p + "-frames", s);
        h += trajectory_plot(p + "-top", s, 0, 1, "top (x-y)");
        h += trajectory_plot(p + "-side", s, 0, 2, "side (x-z)");
        h += cdf_plot(p + "-rre", "RRE CDF over recovered pairs", "RRE (deg)", s.rre_histogram, 1.0);
        h += cdf_plot(p + "-rte", "RTE CDF over recovered pairs", "RTE (cm, last bin = over 1 m)", s.rte_histogram, 1.0);
        h += curve_plot(p + "-curve", "threshold curve", s.threshold_curve);
      } else {
        h += "<p>No frame recovered.</p>";
      }
      h += "</div>\n";
    }
  }
  if (agg.recon) {
    h += "<h2>Reconstruction evaluation (shaped like Tab. 2)</h2>\n" + md_table_to_html(recon_table(report, *agg.recon));
    h += "<h3>Per sequence</h3>\n" + md_table_to_html(recon_sequence_table(report.recons));
    h += "<p>Point and face colours: distance to the other surface, blue 0 to red &ge; 5 mm (the F-score threshold); "
         "mesh renders are orthographic views in the GT box frame.</p>\n";
    int k = 0;
    for (const auto& r : report.recons) {
      const std::string p = fmt::format("rec{}", k++);
      h += "<h3>" + core::html_escape(r.name) + "</h3>\n<div class=\"plots\">";
      if (!r.has_mesh) {
        h += "<p>No mesh.</p>";
      } else {
        const double clamp = report.recon_options ? report.recon_options->threshold_m : 0.005;
        h += error_points_plot(p + "-acc-xy", "reconstruction -> GT (accuracy), front", r.plot_pred_points, r.plot_pred_dist_m, clamp, 0, 1);
        h += error_points_plot(p + "-acc-xz", "reconstruction -> GT (accuracy), top", r.plot_pred_points, r.plot_pred_dist_m, clamp, 0, 2);
        h += error_points_plot(p + "-comp-xy", "GT -> reconstruction (completion), front", r.plot_gt_points, r.plot_gt_dist_m, clamp, 0, 1);
        h += error_points_plot(p + "-comp-xz", "GT -> reconstruction (completion), top", r.plot_gt_points, r.plot_gt_dist_m, clamp, 0, 2);
        if (!r.plot_pred_mesh.faces.empty()) {
          h += error_mesh_svg("reconstruction coloured by distance to GT, front", r.plot_pred_mesh, clamp, 0, 1);
          h += error_mesh_svg("reconstruction coloured by distance to GT, top", r.plot_pred_mesh, clamp, 0, 2);
        }
        if (!r.plot_gt_mesh.faces.empty()) {
          h += error_mesh_svg("GT coloured by distance to the reconstruction, front", r.plot_gt_mesh, clamp, 0, 1);
        }
      }
      h += "</div>\n";
    }
  }
  h += "</body></html>\n";
  return h;
}

void write_report(const EvalReport& report, const std::filesystem::path& dir) {
  core::ensure_directory(dir);
  core::write_file_atomic(dir / "results.json", report_json(report).dump(2) + "\n");
  core::write_file_atomic(dir / "report.md", report_markdown(report));
  core::write_file_atomic(dir / "report.html", report_html(report));
}

}  // namespace host3r::eval
