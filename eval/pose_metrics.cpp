#include "eval/pose_metrics.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "core/geometry/angles.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/so3.h"
#include "core/geometry/umeyama.h"
#include "core/util/check.h"
#include "core/util/stats.h"

namespace host3r::eval {

namespace {


double median(std::vector<double> v) { return v.empty() ? core::kNaN : core::median(std::move(v)); }

Eigen::Vector3d position_of(const Eigen::Matrix4d& world_from_cam, PositionSource source) {
  if (source == PositionSource::kCameraCentre) return world_from_cam.topRightCorner<3, 1>();
  return core::Rigid3d::from_matrix(world_from_cam).target_origin_in_source();
}

// The protocol's similarity: Umeyama with scale. When it is not determined (M < 3 or collinear
// positions) every rotation about the line is a minimiser; take the minimal rotation taking the
// estimate's line onto GT's, with the least-squares scale (what an SVD solver returns up to
// that free rotation).
core::Sim3d similarity_alignment(const std::vector<Eigen::Vector3d>& c_est, const std::vector<Eigen::Vector3d>& c_gt,
                                 std::vector<std::string>& notes) {
  const auto n = static_cast<Eigen::Index>(c_est.size());
  const Eigen::Map<const Eigen::Matrix3Xd> src(c_est[0].data(), 3, n), dst(c_gt[0].data(), 3, n);
  const core::AlignmentResult fit = core::umeyama(src, dst);
  if (fit.ok()) return fit.dst_from_src;
  notes.push_back(fmt::format("similarity alignment not unique ({}): the minimal rotation onto the GT line was used",
                              fit.message));
  // Plain loops over fixed-size types (dynamic-size Eigen reductions trip GCC 12's
  // maybe-uninitialized false positive under AVX-512).
  Eigen::Vector3d mu_src = Eigen::Vector3d::Zero(), mu_dst = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < c_est.size(); ++i) mu_src += c_est[i], mu_dst += c_gt[i];
  mu_src /= static_cast<double>(n);
  mu_dst /= static_cast<double>(n);
  Eigen::Matrix3d cov_src = Eigen::Matrix3d::Zero(), cov_dst = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < c_est.size(); ++i) {
    cov_src += (c_est[i] - mu_src) * (c_est[i] - mu_src).transpose();
    cov_dst += (c_gt[i] - mu_dst) * (c_gt[i] - mu_dst).transpose();
  }
  core::Sim3d out;
  if (cov_src.trace() > 0 && cov_dst.trace() > 0) {
    Eigen::JacobiSVD<Eigen::Matrix3d> sa(cov_src, Eigen::ComputeFullU), sb(cov_dst, Eigen::ComputeFullU);
    const Eigen::Vector3d da = sa.matrixU().col(0);
    Eigen::Vector3d db = sb.matrixU().col(0);
    double order = 0;
    for (size_t i = 0; i < c_est.size(); ++i) order += (c_gt[i] - mu_dst).dot(db) * (c_est[i] - mu_src).dot(da);
    if (order < 0) db = -db;  // keep the order along the line
    out.rotation = Eigen::Quaterniond::FromTwoVectors(da, db).toRotationMatrix();
    double num = 0;
    for (size_t i = 0; i < c_est.size(); ++i) num += (c_gt[i] - mu_dst).dot(out.rotation * (c_est[i] - mu_src));
    out.scale = num > 0 ? num / cov_src.trace() : 1.0;
  }
  out.translation = mu_dst - out.scale * (out.rotation * mu_src);
  return out;
}

core::Sim3d first_frame_alignment(const Eigen::Matrix3d& r_gt0, const Eigen::Matrix3d& r_est0,
                                  const std::vector<Eigen::Vector3d>& c_gt,
                                  const std::vector<Eigen::Vector3d>& c_est, double fixed_scale) {
  core::Sim3d a;
  a.rotation = r_gt0 * r_est0.transpose();
  if (fixed_scale > 0) {
    a.scale = fixed_scale;
  } else {
    double num = 0, den = 0;
    for (size_t i = 1; i < c_gt.size(); ++i) {
      const Eigen::Vector3d de = a.rotation * (c_est[i] - c_est[0]);
      num += (c_gt[i] - c_gt[0]).dot(de);
      den += de.squaredNorm();
    }
    a.scale = den > 0 && num > 0 ? num / den : 1.0;
  }
  a.translation = c_gt[0] - a.scale * (a.rotation * c_est[0]);
  return a;
}

}  // namespace

std::vector<PoseThreshold> showme_pose_thresholds() {
  return {{5, 0.05}, {10, 0.10}, {15, 0.15}, {20, 0.20}, {25, 0.25}, {30, 0.30}};
}

void PoseEvalOptions::check() const {
  if (thresholds.empty()) core::throw_input_error("pose evaluation: no thresholds given");
  for (const auto& t : thresholds) {
    if (!(t.deg > 0) || !(t.m > 0)) {
      core::throw_input_error("pose evaluation: threshold ({} deg, {} m) must be positive", t.deg, t.m);
    }
  }
  if (curve_max_deg < 0 || curve_max_deg > 180) {
    core::throw_input_error("pose evaluation: curve_max_deg is {}, expected 0..180", curve_max_deg);
  }
}

namespace {

// The frames present in both, in GT id order: their rotations and positions (world_from_cam).
struct MatchedFrames {
  std::vector<Eigen::Matrix3d> r_gt, r_est;
  std::vector<Eigen::Vector3d> c_gt, c_est;
};

// Matches estimate to GT by frame id (recovered / missing ids, estimates without GT, the
// detection rate); throws InputError on duplicate ids or an empty GT.
MatchedFrames match_frames(const std::vector<core::FramePose>& gt, const std::vector<core::FramePose>& est,
                           const PoseEvalOptions& options, SequencePoseResult& out) {
  std::map<int64_t, const core::FramePose*> gt_by_id;
  for (const auto& p : gt) {
    if (!gt_by_id.emplace(p.id, &p).second) {
      core::throw_input_error("{}: GT frame id {} appears twice", out.name, p.id);
    }
  }
  std::map<int64_t, const core::FramePose*> est_by_id;
  for (const auto& p : est) {
    if (!est_by_id.emplace(p.id, &p).second) {
      core::throw_input_error("{}: estimated frame id {} appears twice", out.name, p.id);
    }
    if (!gt_by_id.count(p.id)) ++out.num_est_without_gt;
  }
  out.num_gt_frames = static_cast<int64_t>(gt_by_id.size());
  if (out.num_gt_frames == 0) core::throw_input_error("{}: the GT has no frames", out.name);

  MatchedFrames f;
  for (const auto& [id, g] : gt_by_id) {
    const auto it = est_by_id.find(id);
    if (it == est_by_id.end()) {
      out.missing_ids.push_back(id);
      continue;
    }
    out.recovered_ids.push_back(id);
    f.r_gt.push_back(g->world_from_cam.topLeftCorner<3, 3>());
    f.r_est.push_back(it->second->world_from_cam.topLeftCorner<3, 3>());
    f.c_gt.push_back(position_of(g->world_from_cam, options.positions));
    f.c_est.push_back(position_of(it->second->world_from_cam, options.positions));
  }
  out.num_recovered = static_cast<int64_t>(out.recovered_ids.size());
  out.detection_rate_percent =
      100.0 * static_cast<double>(out.recovered_ids.size()) / static_cast<double>(out.num_gt_frames);
  return f;
}

// Where the options deviate from the protocol, and the notes every result carries.
void note_deviations(const PoseEvalOptions& options, SequencePoseResult& out) {
  if (options.alignment == PoseAlignment::kFirstFrame) {
    out.deviations.push_back(
        "alignment: first-frame variant (rotation and position from the first common frame, scale " +
        (options.first_frame_scale > 0 ? fmt::format("fixed to {}", options.first_frame_scale)
                                       : std::string("by least squares on positions relative to it")) +
        "); the protocol aligns all camera positions with a similarity (Umeyama with scale)");
  }
  if (options.positions == PositionSource::kCamFromObjTranslation) {
    out.deviations.push_back(
        "positions: translation of cam_from_obj (as the public script eval_colmap_rel_pose_latest.py); "
        "the protocol uses camera positions, the translation of world_from_cam");
  }
  if (out.num_est_without_gt > 0) {
    out.deviations.push_back(fmt::format(
        "{} estimated frame(s) have no GT pose and were ignored (the public script only reads estimates of "
        "GT frames)",
        out.num_est_without_gt));
  }
  const auto defaults = showme_pose_thresholds();
  const bool default_thresholds =
      options.thresholds.size() == defaults.size() &&
      std::equal(defaults.begin(), defaults.end(), options.thresholds.begin(),
                 [](const PoseThreshold& a, const PoseThreshold& b) { return a.deg == b.deg && a.m == b.m; });
  if (!default_thresholds) out.deviations.push_back("thresholds: not the protocol's six (deg, m) pairs");
  out.notes.push_back(
      "RRE uses Rrel = R_i^-1 R_j of world_from_cam; the public script uses R_j R_i^-1 of cam_from_obj, "
      "which has the same geodesic angle");
  out.notes.push_back("RTE is computed on the aligned estimated positions, as in the public script");
}

// The similarity (or first-frame alignment) of the estimate onto GT, the aligned positions and
// the per-frame absolute errors; returns c_gt_i - A(c_est_i) per frame (RTE_ij = |delta_i - delta_j|).
std::vector<Eigen::Vector3d> align_estimate(const MatchedFrames& f, const PoseEvalOptions& options,
                                            SequencePoseResult& out) {
  const size_t m = f.r_gt.size();
  out.est_to_gt = options.alignment == PoseAlignment::kSimilarity
                      ? similarity_alignment(f.c_est, f.c_gt, out.notes)
                      : first_frame_alignment(f.r_gt[0], f.r_est[0], f.c_gt, f.c_est, options.first_frame_scale);
  std::vector<Eigen::Vector3d> delta(m);  // c_gt_i - A(c_est_i); RTE_ij = |delta_i - delta_j|
  out.gt_positions = f.c_gt;
  for (size_t i = 0; i < m; ++i) {
    out.est_positions_aligned.push_back(out.est_to_gt * f.c_est[i]);
    delta[i] = f.c_gt[i] - out.est_positions_aligned[i];
    out.frame_abs_trans_m.push_back(delta[i].norm());
    out.frame_abs_rot_deg.push_back(
        core::so3::geodesic_distance(f.r_gt[i], out.est_to_gt.rotation * f.r_est[i]) * core::kDegPerRad);
  }

  return delta;
}

// RRE / RTE over all ordered pairs of recovered frames, the threshold scores over N^2 (N = GT
// frames, so missing frames count as failures), the curve and the histograms.
void pairwise_scores(const MatchedFrames& f, const std::vector<Eigen::Vector3d>& delta, const PoseEvalOptions& options,
                     SequencePoseResult& out) {
  const size_t m = f.r_gt.size();
  const double n = static_cast<double>(out.num_gt_frames);
  const auto& r_gt = f.r_gt;
  const auto& r_est = f.r_est;
  const int curve_n = options.curve_max_deg;
  std::vector<int64_t> curve_counts(static_cast<size_t>(curve_n), 0);
  std::vector<int64_t> both(options.thresholds.size(), 0), rot_only(both.size(), 0), trans_only(both.size(), 0);
  std::vector<double> rre_all(m * m), rte_all(m * m);
  out.frame_rre_mean_deg.assign(m, 0.0);
  out.frame_rte_mean_m.assign(m, 0.0);
  for (size_t i = 0; i < m; ++i) {
    for (size_t j = 0; j < m; ++j) {
      const Eigen::Matrix3d rel_gt = r_gt[i].transpose() * r_gt[j];
      const Eigen::Matrix3d rel_est = r_est[i].transpose() * r_est[j];
      const double rre = i == j ? 0.0 : core::so3::geodesic_distance(rel_gt, rel_est) * core::kDegPerRad;
      const double rte = i == j ? 0.0 : (delta[i] - delta[j]).norm();
      rre_all[i * m + j] = rre;
      rte_all[i * m + j] = rte;
      out.frame_rre_mean_deg[i] += rre;
      out.frame_rte_mean_m[i] += rte;
      for (size_t k = 0; k < options.thresholds.size(); ++k) {
        const bool r_ok = rre < options.thresholds[k].deg;
        const bool t_ok = rte < options.thresholds[k].m;
        rot_only[k] += r_ok;
        trans_only[k] += t_ok;
        both[k] += r_ok && t_ok;
      }
      for (int d = 1; d <= curve_n; ++d) {
        if (rre < d && rte < d * 0.01) ++curve_counts[static_cast<size_t>(d - 1)];
      }
      ++out.rre_histogram[std::min<size_t>(179, static_cast<size_t>(rre))];
      ++out.rte_histogram[std::min<size_t>(100, static_cast<size_t>(rte * 100.0))];
    }
    out.frame_rre_mean_deg[i] /= static_cast<double>(m);
    out.frame_rte_mean_m[i] /= static_cast<double>(m);
  }
  const double pairs = static_cast<double>(m) * static_cast<double>(m);
  const double n2 = n * n;
  out.rre_mean_deg = std::accumulate(rre_all.begin(), rre_all.end(), 0.0) / pairs;
  out.rte_mean_m = std::accumulate(rte_all.begin(), rte_all.end(), 0.0) / pairs;
  out.rre_median_deg = median(std::move(rre_all));
  out.rte_median_m = median(std::move(rte_all));
  out.abs_trans_mean_m =
      std::accumulate(out.frame_abs_trans_m.begin(), out.frame_abs_trans_m.end(), 0.0) / static_cast<double>(m);
  out.abs_trans_median_m = median(out.frame_abs_trans_m);
  out.abs_rot_mean_deg =
      std::accumulate(out.frame_abs_rot_deg.begin(), out.frame_abs_rot_deg.end(), 0.0) / static_cast<double>(m);
  out.abs_rot_median_deg = median(out.frame_abs_rot_deg);
  for (size_t k = 0; k < options.thresholds.size(); ++k) {
    out.thresholds[k].pairs = both[k];
    out.thresholds[k].score_percent = 100.0 * static_cast<double>(both[k]) / n2;
    out.thresholds[k].rre_percent = 100.0 * static_cast<double>(rot_only[k]) / n2;
    out.thresholds[k].rte_percent = 100.0 * static_cast<double>(trans_only[k]) / n2;
  }
  for (int d = 1; d <= curve_n; ++d) {
    out.threshold_curve.emplace_back(d, 100.0 * static_cast<double>(curve_counts[static_cast<size_t>(d - 1)]) / n2);
  }
}

}  // namespace

SequencePoseResult evaluate_poses(const std::vector<core::FramePose>& gt, const std::vector<core::FramePose>& est,
                                  const PoseEvalOptions& options, std::string name) {
  options.check();
  SequencePoseResult out;
  out.name = std::move(name);
  const MatchedFrames frames = match_frames(gt, est, options, out);
  note_deviations(options, out);
  out.rre_histogram.assign(180, 0);
  out.rte_histogram.assign(101, 0);
  for (const auto& t : options.thresholds) out.thresholds.push_back({t, 0, 0, 0, 0});
  if (frames.r_gt.empty()) {
    out.rre_mean_deg = out.rre_median_deg = out.rte_mean_m = out.rte_median_m = core::kNaN;
    out.abs_trans_mean_m = out.abs_trans_median_m = core::kNaN;
    out.abs_rot_mean_deg = out.abs_rot_median_deg = core::kNaN;
    for (int d = 1; d <= options.curve_max_deg; ++d) out.threshold_curve.emplace_back(d, 0.0);
    return out;
  }

  const std::vector<Eigen::Vector3d> delta = align_estimate(frames, options, out);
  pairwise_scores(frames, delta, options, out);
  return out;
}

AggregatePoseResult aggregate_poses(const std::vector<SequencePoseResult>& sequences) {
  AggregatePoseResult agg;
  agg.num_sequences = static_cast<int64_t>(sequences.size());
  if (sequences.empty()) return agg;
  std::set<std::string> deviations;
  const size_t nt = sequences[0].thresholds.size();
  const size_t nc = sequences[0].threshold_curve.size();
  agg.thresholds = sequences[0].thresholds;
  for (auto& t : agg.thresholds) t.score_percent = t.rre_percent = t.rte_percent = 0, t.pairs = 0;
  agg.threshold_curve.assign(nc, {0.0, 0.0});
  for (size_t c = 0; c < nc; ++c) agg.threshold_curve[c].first = sequences[0].threshold_curve[c].first;
  for (const auto& s : sequences) {
    HOST3R_CHECK_MSG(s.thresholds.size() == nt && s.threshold_curve.size() == nc,
                     "sequences evaluated with different thresholds");
    agg.detection_rate_percent += s.detection_rate_percent;
    for (size_t k = 0; k < nt; ++k) {
      agg.thresholds[k].score_percent += s.thresholds[k].score_percent;
      agg.thresholds[k].rre_percent += s.thresholds[k].rre_percent;
      agg.thresholds[k].rte_percent += s.thresholds[k].rte_percent;
      agg.thresholds[k].pairs += s.thresholds[k].pairs;
    }
    for (size_t c = 0; c < nc; ++c) agg.threshold_curve[c].second += s.threshold_curve[c].second;
    if (s.num_recovered > 0) {
      ++agg.num_sequences_with_poses;
      agg.rre_mean_deg += s.rre_mean_deg;
      agg.rte_mean_m += s.rte_mean_m;
      agg.abs_trans_mean_m += s.abs_trans_mean_m;
      agg.abs_rot_mean_deg += s.abs_rot_mean_deg;
    }
    for (const auto& d : s.deviations) deviations.insert(d.starts_with("positions") || d.starts_with("alignment") || d.starts_with("thresholds") ? d : s.name + ": " + d);
  }
  const double ns = static_cast<double>(agg.num_sequences);
  agg.detection_rate_percent /= ns;
  for (auto& t : agg.thresholds) t.score_percent /= ns, t.rre_percent /= ns, t.rte_percent /= ns;
  for (auto& c : agg.threshold_curve) c.second /= ns;
  if (agg.num_sequences_with_poses > 0) {
    const double nv = static_cast<double>(agg.num_sequences_with_poses);
    agg.rre_mean_deg /= nv;
    agg.rte_mean_m /= nv;
    agg.abs_trans_mean_m /= nv;
    agg.abs_rot_mean_deg /= nv;
  } else {
    agg.rre_mean_deg = agg.rte_mean_m = agg.abs_trans_mean_m = agg.abs_rot_mean_deg = core::kNaN;
  }
  if (agg.num_sequences_with_poses < agg.num_sequences) {
    deviations.insert(fmt::format(
        "{} sequence(s) recovered no frame: left out of the error means (rotation, translation), counted as 0 "
        "in detection rate and threshold scores; the protocol does not say how to treat them",
        agg.num_sequences - agg.num_sequences_with_poses));
  }
  agg.deviations.assign(deviations.begin(), deviations.end());
  return agg;
}

}  // namespace host3r::eval
