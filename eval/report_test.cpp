#include "eval/report.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <filesystem>

#include "core/util/fs.h"
#include "core/util/svg_plot.h"

namespace host3r::eval {
namespace {

namespace fs = std::filesystem;

std::vector<core::FramePose> circle_trajectory(int n) {
  std::vector<core::FramePose> poses;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    core::FramePose p;
    p.id = i;
    p.world_from_cam.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.world_from_cam.topRightCorner<3, 1>() = Eigen::Vector3d(0.5 * std::cos(a), 0.5 * std::sin(a), 0.1 * std::sin(3 * a));
    poses.push_back(p);
  }
  return poses;
}

EvalReport sample_report() {
  EvalReport r;
  r.method = "host3r <test>";
  PoseEvalOptions o;
  r.pose_options = o;
  const auto gt = circle_trajectory(20);
  auto est = gt;
  est.erase(est.begin() + 5);
  for (auto& p : est) {
    p.world_from_cam.topLeftCorner<3, 3>() =
        p.world_from_cam.topLeftCorner<3, 3>() * Eigen::AngleAxisd(0.05 * static_cast<double>(p.id % 3), Eigen::Vector3d::UnitX()).toRotationMatrix();
  }
  r.poses.push_back(evaluate_poses(gt, est, o, "seq_a"));
  r.poses.push_back(evaluate_poses(gt, {}, o, "seq_empty"));
  r.recon_options = ReconEvalOptions{};
  ReconResult rec;
  rec.name = "seq_a";
  rec.accuracy_cm = 0.61;
  rec.completion_cm = 0.7;
  rec.completion_ratio_percent = 60;
  rec.precision_percent = 55;
  rec.fscore_percent = 2 * 60.0 * 55.0 / 115.0;
  rec.normal_consistency_percent = 90;
  rec.plot_pred_points = {{0, 0, 0}, {0.01, 0.02, 0.0}};
  rec.plot_pred_dist_m = {0.001, 0.01};
  rec.plot_gt_points = {{0, 0, 0.01}};
  rec.plot_gt_dist_m = {0.002};
  // Two faces: one at 0 mm (blue), one at >= 5 mm (red), facing the front view (+z).
  rec.plot_pred_mesh.vertices = {{0, 0, 0}, {0.02, 0, 0}, {0, 0.02, 0}, {0.02, 0.02, 0.001}};
  rec.plot_pred_mesh.faces = {{0, 1, 2}, {1, 3, 2}};
  rec.plot_pred_mesh.vertex_dist_m = {0.0, 0.0, 0.0, 0.02};
  rec.plot_pred_mesh.faces_total = 2;
  r.recons.push_back(rec);
  r.recons.push_back(missing_reconstruction("seq_empty"));
  return r;
}

TEST(Report, JsonHasClearKeysAndNullForUndefined) {
  const auto j = report_json(sample_report());
  EXPECT_EQ(j["format"], "host3r.eval");
  const auto& seq = j["pose"]["sequences"][0];
  EXPECT_EQ(seq["num_gt_frames"], 20);
  EXPECT_EQ(seq["num_recovered_frames"], 19);
  EXPECT_DOUBLE_EQ(seq["detection_rate_percent"].get<double>(), 95.0);
  EXPECT_TRUE(j["pose"]["sequences"][1]["rre_mean_deg"].is_null());
  EXPECT_DOUBLE_EQ(j["pose"]["aggregate"]["detection_rate_percent"].get<double>(), 47.5);
  EXPECT_FALSE(j["deviations"].empty());  // the empty sequence is named
  const auto& rec = j["reconstruction"]["sequences"][0];
  EXPECT_DOUBLE_EQ(rec["precision_5mm_percent"].get<double>(), 55.0);
  EXPECT_TRUE(rec.contains("completion_ratio_5mm_percent"));
  EXPECT_FALSE(rec.contains("completion_rec"));
  EXPECT_DOUBLE_EQ(j["reconstruction"]["aggregate"]["reconstruction_rate_percent"].get<double>(), 50.0);
  EXPECT_EQ(j["reference"]["pose"].size(), 4u);
}

TEST(Report, MarkdownTablesCarryReferenceRowsAndOurRow) {
  const std::string md = report_markdown(sample_report());
  EXPECT_NE(md.find("| HOSt3R (reference, quoted from the paper) | 18.2 | 0.08 | 100.0 | 50.5 | 86.3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| HOSt3R + HHOR (reference, quoted from the paper) | 0.58 | 0.59 | – | – | 56.4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **host3r <test>** (this run, 2 sequences) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| seq_empty | 20 | 0 | 0.0 | – |"), std::string::npos) << md;
  EXPECT_NE(md.find("Deviations from the protocol"), std::string::npos);
  EXPECT_NE(md.find("completion_rec"), std::string::npos);  // the note on the public script's key
}

TEST(Report, HtmlIsSelfContainedWithPlots) {
  const std::string html = report_html(sample_report());
  EXPECT_TRUE(html.starts_with("<!DOCTYPE html>"));
  size_t open = 0, close = 0;
  for (size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) ++open;
  for (size_t p = html.find("</svg>"); p != std::string::npos; p = html.find("</svg>", p + 1)) ++close;
  EXPECT_EQ(open, close);
  EXPECT_GE(open, 1u + 6u + 4u + 2u);  // aggregate curve, six pose plots, four recon point plots, two mesh views
  EXPECT_NE(html.find("reconstruction coloured by distance to GT, front"), std::string::npos);
  EXPECT_NE(html.find("2 of 2 faces"), std::string::npos);
  // Face at 0 mm with a full-facing normal: pure core::error_color(0) = #000080 at shade 1.
  EXPECT_NE(html.find("fill=\"#000080\"/>"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("nan"), std::string::npos);
  EXPECT_NE(html.find("host3r &lt;test&gt;"), std::string::npos);  // escaped
  EXPECT_NE(html.find("class=\"ref\""), std::string::npos);
}

// The protocol line cites the SHOWMe paper and the project's own documentation, never a file
// outside the project (the first line of every output names the protocol).
TEST(Report, ProtocolCitesThePaperAndTheProjectsDocs) {
  const EvalReport r = sample_report();
  const std::string md = report_markdown(r), html = report_html(r), json = report_json(r).dump();
  for (const std::string* text : {&md, &html, &json}) {
    EXPECT_NE(text->find("SHOWMe benchmark protocol (Swamy et al., ICCV Workshops 2023)"), std::string::npos);
    EXPECT_NE(text->find("eval/README.md"), std::string::npos);
    EXPECT_EQ(text->find("shared/"), std::string::npos);
    EXPECT_EQ(text->find("spec/evaluation.md"), std::string::npos);
  }
  EXPECT_NE(md.find("Protocol: SHOWMe benchmark protocol"), std::string::npos);
  EXPECT_LT(md.find("Protocol:"), md.find("\n\n## "));  // right below the title
}

TEST(Report, WritesThreeFiles) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("host3r_eval_report_{}", ::getpid());
  fs::remove_all(dir);
  write_report(sample_report(), dir);
  for (const char* f : {"results.json", "report.md", "report.html"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  const auto j = nlohmann::json::parse(core::read_file_text(dir / "results.json"));
  EXPECT_EQ(j["method"], "host3r <test>");
  fs::remove_all(dir);
}

TEST(SvgPlot, ColoursAndEscaping) {
  EXPECT_EQ(core::error_color(0.0), "#000080");
  EXPECT_EQ(core::error_color(1.0), "#800000");
  EXPECT_EQ(core::error_color(0.5), "#80ff80");
  EXPECT_EQ(core::html_escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
  core::PlotSpec p;
  p.series.push_back({"s", "#000", {0, 1, NAN, 3}, {0, 1, 2, 3}});
  const std::string svg = core::svg_plot(p);
  EXPECT_EQ(std::count(svg.begin(), svg.end(), '\n') > 3, true);
  size_t lines = 0;
  for (size_t q = svg.find("<polyline"); q != std::string::npos; q = svg.find("<polyline", q + 1)) ++lines;
  EXPECT_EQ(lines, 2u);  // broken at the NaN
}

}  // namespace
}  // namespace host3r::eval
