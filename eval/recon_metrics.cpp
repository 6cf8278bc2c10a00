#include "eval/recon_metrics.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <set>

#include "core/util/check.h"
#include "eval/mesh_sampling.h"
#include "core/geometry/nearest_neighbors.h"
#include "core/util/stats.h"

namespace host3r::eval {

namespace {


double mean(const std::vector<double>& v) {
  if (v.empty()) return core::kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

std::vector<double> nn_distances(const core::PointKdTree& tree, const std::vector<Eigen::Vector3d>& queries) {
  const auto hits = tree.nearest_all(queries);
  std::vector<double> d(hits.size());
  for (size_t i = 0; i < hits.size(); ++i) d[i] = hits[i].distance;
  return d;
}

double fraction_below(const std::vector<double>& d, double threshold) {
  if (d.empty()) return 0.0;
  int64_t n = 0;
  for (double x : d) n += x < threshold;
  return static_cast<double>(n) / static_cast<double>(d.size());
}

// Mean |n_a . n_b(nearest b point)| over the a samples.
double normal_agreement(const SurfaceSamples& a, const SurfaceSamples& b) {
  if (a.points.empty() || b.points.empty()) return core::kNaN;
  const core::PointKdTree tree(b.points);
  const auto hits = tree.nearest_all(a.points);
  double s = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    s += std::abs(a.face_normals[i].dot(b.face_normals[static_cast<size_t>(hits[i].index)]));
  }
  return s / static_cast<double>(hits.size());
}

void keep_plot_subset(const std::vector<Eigen::Vector3d>& pts, const std::vector<double>& dist, int64_t count,
                      std::vector<Eigen::Vector3d>& out_pts, std::vector<double>& out_dist) {
  if (pts.empty() || count <= 0) return;
  const size_t stride = std::max<size_t>(1, pts.size() / static_cast<size_t>(count));
  for (size_t i = 0; i < pts.size(); i += stride) {
    out_pts.push_back(pts[i]);
    out_dist.push_back(dist[i]);
  }
}

ErrorMesh error_mesh(const std::vector<Eigen::Vector3d>& vertices, const std::vector<Eigen::Vector3i>& faces,
                     const core::PointKdTree& other, int64_t max_faces) {
  ErrorMesh e;
  e.vertices = vertices;
  e.faces_total = static_cast<int64_t>(faces.size());
  const size_t stride = max_faces > 0 ? std::max<size_t>(1, (faces.size() + static_cast<size_t>(max_faces) - 1) /
                                                                static_cast<size_t>(max_faces))
                                      : 1;
  for (size_t f = 0; f < faces.size(); f += stride) e.faces.push_back(faces[f]);
  e.vertex_dist_m = nn_distances(other, e.vertices);
  return e;
}

void validate_mesh(const MeshD& m, const core::TriangleMesh& src, const char* role) {
  const int64_t nv = static_cast<int64_t>(m.vertices.size());
  for (size_t f = 0; f < m.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (m.faces[f][k] < 0 || m.faces[f][k] >= nv) {
        core::throw_input_error("{} mesh '{}': face {} references vertex {}, expected 0..{}", role, src.name, f,
                                m.faces[f][k], nv - 1);
      }
    }
  }
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    if (!m.vertices[i].allFinite()) {
      core::throw_input_error("{} mesh '{}': vertex {} is not finite", role, src.name, i);
    }
  }
}

}  // namespace

void ReconEvalOptions::check() const {
  if (!(crop_scale > 0)) core::throw_input_error("reconstruction evaluation: crop_scale {} must be > 0", crop_scale);
  if (num_samples <= 0) core::throw_input_error("reconstruction evaluation: num_samples {} must be > 0", num_samples);
  if (!(threshold_m > 0)) core::throw_input_error("reconstruction evaluation: threshold {} m must be > 0", threshold_m);
  if (icp && !(icp_options.max_correspondence_distance > 0)) {
    core::throw_input_error("reconstruction evaluation: ICP max correspondence distance must be > 0");
  }
  if (pred_to_gt && !(pred_to_gt->scale > 0)) {
    core::throw_input_error("reconstruction evaluation: pred_to_gt scale {} must be > 0", pred_to_gt->scale);
  }
}

std::string public_script_key_note() {
  return "the public script stores the precision (% of predicted points within 5 mm of GT) under the key "
         "'completion_rec' (it stores no completion distance) and the normal completion under 'normal_acc'; here "
         "each value has its own name";
}

ReconResult missing_reconstruction(std::string name) {
  ReconResult r;
  r.name = std::move(name);
  r.has_mesh = false;
  r.accuracy_cm = r.completion_cm = core::kNaN;
  r.normal_accuracy_percent = r.normal_completion_percent = r.normal_consistency_percent = core::kNaN;
  return r;
}

ReconResult evaluate_reconstruction(const core::TriangleMesh& pred_mesh, const core::TriangleMesh& gt_mesh,
                                    const ReconEvalOptions& options, std::string name) {
  options.check();
  ReconResult out;
  out.name = std::move(name);
  MeshD pred = to_double(pred_mesh);
  MeshD gt = to_double(gt_mesh);
  validate_mesh(pred, pred_mesh, "predicted");
  validate_mesh(gt, gt_mesh, "GT");
  if (gt.faces.empty() || !(surface_area(gt) > 0)) {
    core::throw_input_error("GT mesh '{}' has no face of positive area", gt_mesh.name);
  }
  out.pred_faces = static_cast<int64_t>(pred.faces.size());

  if (options.pred_to_gt) {
    for (auto& v : pred.vertices) v = *options.pred_to_gt * v;
  } else {
    out.notes.push_back("no pred_to_gt similarity given: the prediction is assumed to be in the GT frame already");
  }
  if (options.icp) {
    out.icp = icp_point_to_point(pred.vertices, gt.vertices, options.icp_options);
    out.icp_applied = true;
    const Eigen::Matrix3d r = out.icp.target_from_source.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = out.icp.target_from_source.topRightCorner<3, 1>();
    for (auto& v : pred.vertices) v = r * v + t;
  }

  out.gt_box = oriented_bounds(gt.vertices, "GT mesh");
  for (auto& v : gt.vertices) v = out.gt_box.to_box(v);
  for (auto& v : pred.vertices) v = out.gt_box.to_box(v);
  // The GT vertices' own min/max in the box frame, as the script uses them (= -+extents/2).
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& v : gt.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  lo *= options.crop_scale;
  hi *= options.crop_scale;
  std::vector<char> keep(pred.vertices.size());
  for (size_t i = 0; i < pred.vertices.size(); ++i) {
    const Eigen::Vector3d& v = pred.vertices[i];
    keep[i] = (v.array() > lo.array()).all() && (v.array() < hi.array()).all();
  }
  std::vector<Eigen::Vector3i> kept_faces;
  for (const auto& f : pred.faces) {
    if (keep[static_cast<size_t>(f[0])] && keep[static_cast<size_t>(f[1])] && keep[static_cast<size_t>(f[2])]) {
      kept_faces.push_back(f);
    }
  }
  pred.faces = std::move(kept_faces);
  out.pred_faces_after_crop = static_cast<int64_t>(pred.faces.size());

  const SurfaceSamples pred_s = sample_surface(pred, options.num_samples, options.seed, 0);
  const SurfaceSamples gt_s = sample_surface(gt, options.num_samples, options.seed, 1);
  out.pred_samples = static_cast<int64_t>(pred_s.points.size());
  out.gt_samples = static_cast<int64_t>(gt_s.points.size());
  if (pred_s.points.empty()) {
    out.notes.push_back("the prediction has no surface left after the crop: distances undefined, ratios 0");
  }
  const core::PointKdTree gt_tree(gt_s.points);
  const core::PointKdTree pred_tree(pred_s.points);
  const std::vector<double> d_pred_to_gt = nn_distances(gt_tree, pred_s.points);
  const std::vector<double> d_gt_to_pred =
      pred_s.points.empty() ? std::vector<double>() : nn_distances(pred_tree, gt_s.points);
  out.accuracy_cm = 100.0 * mean(d_pred_to_gt);
  out.completion_cm = 100.0 * mean(d_gt_to_pred);
  const double recall = fraction_below(d_gt_to_pred, options.threshold_m);
  const double precision = fraction_below(d_pred_to_gt, options.threshold_m);
  out.completion_ratio_percent = 100.0 * recall;
  out.precision_percent = 100.0 * precision;
  out.fscore_percent = precision + recall > 0 ? 100.0 * 2.0 * precision * recall / (precision + recall) : 0.0;

  if (options.normal_consistency) {
    const SurfaceSamples pred_n = sample_surface(pred, options.num_samples, options.seed, 2);
    const SurfaceSamples gt_n = sample_surface(gt, options.num_samples, options.seed, 3);
    out.normal_accuracy_percent = 100.0 * normal_agreement(pred_n, gt_n);
    out.normal_completion_percent = 100.0 * normal_agreement(gt_n, pred_n);
    out.normal_consistency_percent = 0.5 * (out.normal_accuracy_percent + out.normal_completion_percent);
  } else {
    out.normal_accuracy_percent = out.normal_completion_percent = out.normal_consistency_percent = core::kNaN;
  }
  keep_plot_subset(pred_s.points, d_pred_to_gt, options.num_plot_points, out.plot_pred_points, out.plot_pred_dist_m);
  if (!pred.faces.empty()) {
    out.plot_pred_mesh = error_mesh(pred.vertices, pred.faces, gt_tree, options.num_plot_faces);
  }
  if (!d_gt_to_pred.empty()) {
    keep_plot_subset(gt_s.points, d_gt_to_pred, options.num_plot_points, out.plot_gt_points, out.plot_gt_dist_m);
    out.plot_gt_mesh = error_mesh(gt.vertices, gt.faces, pred_tree, options.num_plot_faces);
  }

  if (options.crop_scale != 1.05) out.deviations.push_back(fmt::format("crop scale {} (protocol: 1.05)", options.crop_scale));
  if (options.num_samples != 100000) {
    out.deviations.push_back(fmt::format("{} surface samples (protocol: 100,000)", options.num_samples));
  }
  if (options.threshold_m != 0.005) {
    out.deviations.push_back(fmt::format("distance threshold {} m (protocol: 0.005 m)", options.threshold_m));
  }
  if (options.icp && (options.icp_options.max_correspondence_distance != 0.1)) {
    out.deviations.push_back(fmt::format("ICP max correspondence distance {} m (protocol: 0.1 m)",
                                         options.icp_options.max_correspondence_distance));
  }
  out.notes.push_back(public_script_key_note());
  out.notes.push_back(
      "samples are drawn with host3r's Philox generator, so the numbers match the script's in distribution, "
      "not bit for bit");
  return out;
}

AggregateReconResult aggregate_reconstructions(const std::vector<ReconResult>& sequences) {
  AggregateReconResult agg;
  agg.num_sequences = static_cast<int64_t>(sequences.size());
  std::set<std::string> deviations;
  struct Acc {
    double sum = 0;
    int64_t n = 0;
    void add(double v) {
      if (std::isfinite(v)) sum += v, ++n;
    }
    double value() const { return n ? sum / static_cast<double>(n) : core::kNaN; }
  } acc, comp, cr, prec, f, nc;
  for (const auto& s : sequences) {
    for (const auto& d : s.deviations) deviations.insert(d);
    if (!s.has_mesh) continue;
    ++agg.num_with_mesh;
    acc.add(s.accuracy_cm);
    comp.add(s.completion_cm);
    cr.add(s.completion_ratio_percent);
    prec.add(s.precision_percent);
    f.add(s.fscore_percent);
    nc.add(s.normal_consistency_percent);
  }
  agg.reconstruction_rate_percent =
      agg.num_sequences ? 100.0 * static_cast<double>(agg.num_with_mesh) / static_cast<double>(agg.num_sequences) : core::kNaN;
  agg.accuracy_cm = acc.value();
  agg.completion_cm = comp.value();
  agg.completion_ratio_percent = cr.value();
  agg.precision_percent = prec.value();
  agg.fscore_percent = f.value();
  agg.normal_consistency_percent = nc.value();
  if (acc.n < agg.num_with_mesh) {
    deviations.insert(fmt::format("{} mesh(es) had no surface inside the GT box: left out of the accuracy mean",
                                  agg.num_with_mesh - acc.n));
  }
  agg.deviations.assign(deviations.begin(), deviations.end());
  return agg;
}

}  // namespace host3r::eval
