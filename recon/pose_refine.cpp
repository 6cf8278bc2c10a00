#include "recon/pose_refine.h"

#include <Eigen/Dense>
#include <Eigen/Sparse>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <nlohmann/json.hpp>

#include "core/geometry/angles.h"
#include "core/geometry/nearest_neighbors.h"
#include "core/geometry/so3.h"
#include "core/geometry/umeyama.h"
#include "core/util/check.h"
#include "core/io/json.h"
#include "core/util/rng.h"
#include "core/util/stats.h"
#include "core/util/timer.h"

namespace host3r::recon {

void PoseRefineOptions::check() const {
  auto positive = [](const char* name, double v) {
    if (!(v > 0)) core::throw_input_error("pose refinement: {} must be > 0, got {}", name, v);
  };
  positive("rounds", rounds);
  positive("points_per_frame", points_per_frame);
  positive("neighbours", neighbours);
  positive("start_gate", start_gate);
  positive("end_gate", end_gate);
  positive("max_step_deg", max_step_deg);
  positive("max_correction_deg", max_correction_deg);
  if (end_gate > start_gate)
    core::throw_input_error("pose refinement: end_gate {} must not exceed start_gate {}", end_gate, start_gate);
  if (!(point_weight >= 0) || !(damping >= 0))
    core::throw_input_error("pose refinement: point_weight and damping must be >= 0, got {} and {}", point_weight,
                            damping);
  if (!(max_diverged_fraction > 0 && max_diverged_fraction <= 1))
    core::throw_input_error("pose refinement: max_diverged_fraction must be in (0, 1], got {}", max_diverged_fraction);
  if (!(min_inlier_absolute >= 0 && min_inlier_absolute <= 1))
    core::throw_input_error("pose refinement: min_inlier_absolute must be in [0, 1], got {}", min_inlier_absolute);
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction <= 1))
    core::throw_input_error("pose refinement: min_inlier_fraction must be in [0, 1], got {}", min_inlier_fraction);
}

namespace {

// A frame's points and normals in its camera frame.
struct FramePoints {
  std::vector<Eigen::Vector3d> p, n;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double radius = 0;  // RMS distance to the centroid
};

// Back-projected depth pixels (inside the mask when there is one) whose four-neighbourhood
// gives a normal: central differences where both neighbours are valid and continuous (depth
// within 5 % of the pixel's), one-sided otherwise. Normals face the camera.
FramePoints frame_points(const ReconFrame& f, int max_points, core::Rng rng) {
  const int w = f.camera.width, h = f.camera.height;
  auto valid = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= w || y >= h) return false;
    const size_t i = size_t(y) * w + x;
    const float z = f.depth[i];
    return std::isfinite(z) && z > 0 && (!f.has_mask() || f.mask[i] != 0);
  };
  auto point = [&](int x, int y) { return f.camera.unproject({double(x), double(y)}, f.depth[size_t(y) * w + x]); };
  auto continuous = [&](int x, int y, float z) {
    return valid(x, y) && std::abs(f.depth[size_t(y) * w + x] - z) < 0.05f * z;
  };
  std::vector<Eigen::Vector3d> pts, nrm;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!valid(x, y)) continue;
      const float z = f.depth[size_t(y) * w + x];
      const Eigen::Vector3d c = point(x, y);
      auto diff = [&](int dx, int dy) -> std::pair<bool, Eigen::Vector3d> {
        const bool fwd = continuous(x + dx, y + dy, z), bwd = continuous(x - dx, y - dy, z);
        if (fwd && bwd) return {true, point(x + dx, y + dy) - point(x - dx, y - dy)};
        if (fwd) return {true, point(x + dx, y + dy) - c};
        if (bwd) return {true, c - point(x - dx, y - dy)};
        return {false, {}};
      };
      const auto [okx, gx] = diff(1, 0);
      const auto [oky, gy] = diff(0, 1);
      if (!okx || !oky) continue;
      Eigen::Vector3d n = gx.cross(gy);
      const double len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      if (n.dot(c) > 0) n = -n;
      pts.push_back(c);
      nrm.push_back(n);
    }
  FramePoints out;
  std::vector<size_t> order(pts.size());
  std::iota(order.begin(), order.end(), size_t{0});
  const size_t keep = std::min(order.size(), size_t(max_points));
  for (size_t i = 0; i < keep; ++i) std::swap(order[i], order[size_t(rng.uniform_int(int64_t(i), int64_t(order.size()) - 1))]);
  order.resize(keep);
  std::sort(order.begin(), order.end());
  for (size_t i : order) {
    out.p.push_back(pts[i]);
    out.n.push_back(nrm[i]);
  }
  if (out.p.empty()) return out;
  for (const auto& p : out.p) out.centroid += p;
  out.centroid /= double(out.p.size());
  double s2 = 0;
  for (const auto& p : out.p) s2 += (p - out.centroid).squaredNorm();
  out.radius = std::sqrt(s2 / double(out.p.size()));
  return out;
}

// Four points that pin a frame's pose: its centroid and three points one radius away along
// the camera axes (the prior and the gauge compare poses through them).
std::vector<Eigen::Vector3d> anchor_points(const FramePoints& f) {
  const double r = std::max(f.radius, 1e-6);
  return {f.centroid, f.centroid + r * Eigen::Vector3d::UnitX(), f.centroid + r * Eigen::Vector3d::UnitY(),
          f.centroid + r * Eigen::Vector3d::UnitZ()};
}

// The minimal rotation taking unit vector u to unit vector v.
Eigen::Matrix3d rotation_between(const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  const Eigen::Vector3d axis = u.cross(v);
  const double s = axis.norm(), c = u.dot(v);
  if (s < 1e-12) return Eigen::Matrix3d::Identity();
  return core::so3::exp(axis / s * std::atan2(s, c));
}

// The entries of v with keep[i].
std::vector<double> kept(const std::vector<double>& v, const std::vector<char>& keep) {
  std::vector<double> x;
  for (size_t i = 0; i < v.size(); ++i)
    if (keep[i]) x.push_back(v[i]);
  return x;
}

// Cauchy weight of a squared residual at scale `scale`.
double cauchy(double squared, double scale) { return 1.0 / (1.0 + squared / (scale * scale)); }

// The rigid transform that best maps `from` onto `to` (corresponding points), identity when
// they do not determine one.
core::Rigid3d rigid_fit(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  const auto m = long(from.size());
  if (m == 0) return {};
  const core::AlignmentResult fit = core::umeyama(Eigen::Map<const Eigen::Matrix3Xd>(from[0].data(), 3, m),
                                                  Eigen::Map<const Eigen::Matrix3Xd>(to[0].data(), 3, m),
                                                  {.with_scale = false});
  if (!fit.ok()) return {};
  return {fit.dst_from_src.rotation, fit.dst_from_src.translation};
}

struct Correspondences {
  std::vector<Eigen::Vector3d> p, q, nq;  // world: moved point, target point and its normal
  std::vector<size_t> frame;              // the target point's frame
  double rmse = 0;
  int inliers = 0;
};

}  // namespace

PoseChange pose_change(const core::Rigid3d& from, const core::Rigid3d& to) {
  return {core::rad_to_deg(core::rotation_distance(from, to)), core::translation_distance(from, to)};
}

std::vector<core::Rigid3d> refine_poses_from_depth(const ReconInput& input, const PoseRefineOptions& options,
                                                    const std::vector<RelativePosePrior>& priors,
                                                    PoseRefineReport* report) {
  options.check();
  const core::Timer timer;
  const size_t n = input.frames.size();
  std::vector<core::Rigid3d> pose(n);
  for (size_t i = 0; i < n; ++i) pose[i] = input.frames[i].world_from_cam;
  PoseRefineReport rep;
  rep.frames.resize(n);
  std::vector<FramePoints> pts(n);
  std::vector<double> radii;
  std::vector<char> usable(n);
  const core::Rng rng(options.seed, 0x9e3779b9u);
  for (size_t i = 0; i < n; ++i) {
    if (!input.frames[i].has_depth())
      core::throw_input_error("pose refinement needs depth: frame {} of {} has none", input.frames[i].id,
                              input.dir.string());
    pts[i] = frame_points(input.frames[i], options.points_per_frame, rng.substream(i));
    rep.frames[i].points = int(pts[i].p.size());
    usable[i] = pts[i].p.size() >= 10;
    if (usable[i]) radii.push_back(pts[i].radius);
  }
  if (radii.size() < 2)
    core::throw_input_error("pose refinement: {} has fewer than two frames with valid depth (>= 10 points)",
                            input.dir.string());
  const double radius = core::upper_median(radii);
  rep.scene_radius = radius;
  for (const auto& e : priors)
    if (e.a < 0 || e.b < 0 || size_t(e.a) >= n || size_t(e.b) >= n || e.a == e.b || !(e.weight >= 0))
      core::throw_input_error("pose refinement: prior edge ({}, {}) weight {} is not an edge of {} frames", e.a, e.b,
                              e.weight, n);

  auto world_centroid = [&](size_t i) { return Eigen::Vector3d(pose[i] * pts[i].centroid); };
  if (options.recentre) {
    // Consensus centre: per-axis median of the frames' world centroids.
    Eigen::Vector3d centre;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> v;
      for (size_t i = 0; i < n; ++i)
        if (usable[i]) v.push_back(world_centroid(i)[a]);
      centre[a] = core::upper_median(std::move(v));
    }
    for (size_t i = 0; i < n; ++i) {
      if (!usable[i]) continue;
      const Eigen::Vector3d o = pose[i].translation;
      const Eigen::Vector3d u = (world_centroid(i) - o).normalized(), v = (centre - o).normalized();
      pose[i].rotation = rotation_between(u, v) * pose[i].rotation;
    }
  }

  // Frames move in the world about their own centroid: p' = R p + (c - R c + t).
  auto apply = [&](size_t i, const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
    const Eigen::Vector3d c = world_centroid(i);
    pose[i] = core::Rigid3d(r, c - r * c + t) * pose[i];
  };

  std::vector<char> target_ok = usable;  // frames others align to
  std::vector<double> inlier_fraction(n, 0.0);
  const double ln_ratio = std::log(options.end_gate / options.start_gate);
  const double w_point = options.point_weight;

  // Correspondences of frame i against its neighbour frames' trees at `gate`.
  auto correspond = [&](size_t i, const std::vector<std::unique_ptr<core::PointKdTree>>& trees,
                        const std::vector<std::vector<Eigen::Vector3d>>& world_n, const std::vector<size_t>& nbrs,
                        double gate) {
    Correspondences c;
    std::vector<Eigen::Vector3d> moved(pts[i].p.size());
    for (size_t k = 0; k < moved.size(); ++k) moved[k] = pose[i] * pts[i].p[k];
    const double cos_gate = std::cos(core::deg_to_rad(options.normal_gate_deg));
    std::vector<double> best(moved.size(), gate);
    std::vector<std::pair<size_t, int64_t>> hit(moved.size(), {0, -1});
    for (size_t j : nbrs) {
      const auto hits = trees[j]->nearest_all(moved);
      for (size_t k = 0; k < moved.size(); ++k)
        if (hits[k].index >= 0 && hits[k].distance < best[k]) {
          best[k] = hits[k].distance;
          hit[k] = {j, hits[k].index};
        }
    }
    double s2 = 0;
    for (size_t k = 0; k < moved.size(); ++k) {
      if (hit[k].second < 0) continue;
      const auto& tj = trees[hit[k].first]->points();
      const Eigen::Vector3d& q = tj[size_t(hit[k].second)];
      const Eigen::Vector3d np = pose[i].rotation * pts[i].n[k];
      const Eigen::Vector3d& nt = world_n[hit[k].first][size_t(hit[k].second)];
      if (np.dot(nt) < cos_gate) continue;
      const Eigen::Vector3d nq = options.symmetric ? Eigen::Vector3d((np + nt).normalized()) : nt;
      c.p.push_back(moved[k]);
      c.q.push_back(q);
      c.nq.push_back(nq);
      c.frame.push_back(hit[k].first);
      const double r = nq.dot(moved[k] - q);
      s2 += r * r;
    }
    c.inliers = int(c.p.size());
    if (c.inliers > 0) c.rmse = std::sqrt(s2 / c.inliers);
    return c;
  };

  // Neighbour frames of i: the `neighbours` usable targets with the closest viewing directions.
  auto neighbours_of = [&](size_t i, const std::vector<Eigen::Vector3d>& view_dir) {
    std::vector<std::pair<double, size_t>> cand;
    for (size_t j = 0; j < n; ++j)
      if (j != i && target_ok[j]) cand.push_back({-view_dir[i].dot(view_dir[j]), j});
    const size_t k = std::min(cand.size(), size_t(options.neighbours));
    std::partial_sort(cand.begin(), cand.begin() + long(k), cand.end());
    std::vector<size_t> out;
    for (size_t m = 0; m < k; ++m) out.push_back(cand[m].second);
    return out;
  };

  auto build_trees = [&](std::vector<std::unique_ptr<core::PointKdTree>>& trees,
                         std::vector<std::vector<Eigen::Vector3d>>& world_n, std::vector<Eigen::Vector3d>& view_dir) {
    trees.clear();
    trees.resize(n);
    world_n.assign(n, {});
    view_dir.assign(n, Eigen::Vector3d::Zero());
    for (size_t j = 0; j < n; ++j) {
      if (!usable[j]) continue;
      std::vector<Eigen::Vector3d> w(pts[j].p.size());
      world_n[j].resize(pts[j].p.size());
      for (size_t k = 0; k < w.size(); ++k) {
        w[k] = pose[j] * pts[j].p[k];
        world_n[j][k] = pose[j].rotation * pts[j].n[k];
      }
      trees[j] = std::make_unique<core::PointKdTree>(std::move(w));
      view_dir[j] = (pose[j].translation - world_centroid(j)).normalized();
    }
  };

  std::vector<std::unique_ptr<core::PointKdTree>> trees;
  std::vector<std::vector<Eigen::Vector3d>> world_n;
  std::vector<Eigen::Vector3d> view_dir;
  for (int round = 0; round < options.rounds; ++round) {
    const double frac = options.rounds > 1 ? double(round) / (options.rounds - 1) : 1.0;
    const double gate = radius * options.start_gate * std::exp(ln_ratio * frac);
    const double scale = gate / 3;  // Cauchy scale of the residuals
    build_trees(trees, world_n, view_dir);
    std::vector<Eigen::Matrix3d> step_r(n, Eigen::Matrix3d::Identity());
    std::vector<Eigen::Vector3d> step_t(n, Eigen::Vector3d::Zero());
    double sum_step = 0, sum_rmse = 0;
    int moved_frames = 0;
    // One Gauss-Newton step of the joint problem: both ends of every correspondence move.
    // Frame f's update (w_f, t_f) acts about its world centroid c_f: dx = w_f x (x - c_f) + t_f.
    // Point-to-plane r = n.(p - q): J_i = [(p - c_i) x n, n], J_j = -[(q - c_j) x n, n];
    // point-to-point r = p - q: J_i = [-[p - c_i]x, I], J_j = -[-[q - c_j]x, I].
    using Mat6 = Eigen::Matrix<double, 6, 6>;
    std::map<std::pair<size_t, size_t>, Mat6> H;  // (i, j) blocks, i <= j
    Eigen::VectorXd g = Eigen::VectorXd::Zero(long(6 * n));
    auto add_block = [&](size_t a, size_t b, const Mat6& m) {
      if (a <= b) {
        auto [it, fresh] = H.try_emplace({a, b}, Mat6::Zero());
        it->second += m;
      } else {
        auto [it, fresh] = H.try_emplace({b, a}, Mat6::Zero());
        it->second += m.transpose();
      }
    };
    // Adds w |J_a x_a + J_b x_b + r|^2 for rows of a residual (r has R rows).
    auto add_term = [&](size_t a, size_t b, const Eigen::Matrix<double, Eigen::Dynamic, 6>& ja,
                        const Eigen::Matrix<double, Eigen::Dynamic, 6>& jb, const Eigen::VectorXd& r, double w) {
      add_block(a, a, w * ja.transpose() * ja);
      add_block(b, b, w * jb.transpose() * jb);
      add_block(a, b, w * ja.transpose() * jb);
      g.segment<6>(long(6 * a)) += w * ja.transpose() * r;
      g.segment<6>(long(6 * b)) += w * jb.transpose() * r;
    };
    std::vector<Eigen::Vector3d> centre(n, Eigen::Vector3d::Zero());
    for (size_t i = 0; i < n; ++i)
      if (usable[i]) centre[i] = world_centroid(i);
    for (size_t i = 0; i < n; ++i) {
      if (!usable[i]) continue;
      const Correspondences c = correspond(i, trees, world_n, neighbours_of(i, view_dir), gate);
      inlier_fraction[i] = double(c.inliers) / double(pts[i].p.size());
      sum_rmse += c.rmse;
      ++moved_frames;
      for (size_t k = 0; k < c.p.size(); ++k) {
        const size_t j = c.frame[k];
        const Eigen::Vector3d d = c.p[k] - c.q[k], ai = c.p[k] - centre[i], aj = c.q[k] - centre[j];
        const double w = cauchy(d.squaredNorm(), scale);
        Eigen::Matrix<double, Eigen::Dynamic, 6> ja(1, 6), jb(1, 6);
        ja << ai.cross(c.nq[k]).transpose(), c.nq[k].transpose();
        jb << -aj.cross(c.nq[k]).transpose(), -c.nq[k].transpose();
        add_term(i, j, ja, jb, Eigen::VectorXd::Constant(1, c.nq[k].dot(d)), w);
        if (w_point > 0) {
          Eigen::Matrix<double, Eigen::Dynamic, 6> pa(3, 6), pb(3, 6);
          pa << -core::so3::hat(ai), Eigen::Matrix3d::Identity();
          pb << core::so3::hat(aj), -Eigen::Matrix3d::Identity();
          add_term(i, j, pa, pb, d, w * w_point);
        }
      }
    }
    // Prior terms: frame b's anchor points where edge (a, b) and frame a's pose put them.
    for (const auto& e : priors) {
      const size_t a = size_t(e.a), b = size_t(e.b);
      if (e.weight == 0 || !usable[a] || !usable[b]) continue;
      const std::vector<Eigen::Vector3d> anchors = anchor_points(pts[b]);
      const double w = e.weight * std::max(1.0, inlier_fraction[b] * double(pts[b].p.size())) / double(anchors.size());
      core::Rigid3d rel = e.a_from_b;
      if (e.rotation_only) rel.translation = (pose[a].inverse() * pose[b]).translation;
      const core::Rigid3d predicted = pose[a] * rel;
      for (const auto& x : anchors) {
        const Eigen::Vector3d pb = pose[b] * x, pa = predicted * x;  // pa moves with frame a
        Eigen::Matrix<double, Eigen::Dynamic, 6> jb(3, 6), ja(3, 6);
        jb << -core::so3::hat(pb - centre[b]), Eigen::Matrix3d::Identity();
        ja << core::so3::hat(pa - centre[a]), -Eigen::Matrix3d::Identity();
        // Robust like the point terms: an edge that disagrees with the depth by more than the
        // gate fades out instead of holding the frames apart.
        add_term(b, a, jb, ja, pb - pa, w * cauchy((pb - pa).squaredNorm(), scale));
      }
    }
    // Levenberg-Marquardt damping (also fixes the 6 gauge directions), solve.
    std::vector<Eigen::Triplet<double>> trip;
    for (auto& [key, m] : H) {
      if (key.first == key.second)  // Marquardt: each diagonal entry scaled (rotation and translation units differ)
        m.diagonal().array() *= 1 + options.damping;
      for (int r = 0; r < 6; ++r)
        for (int q = 0; q < 6; ++q) {
          if (m(r, q) == 0) continue;
          trip.emplace_back(int(6 * key.first) + r, int(6 * key.second) + q, m(r, q));
          if (key.first != key.second) trip.emplace_back(int(6 * key.second) + q, int(6 * key.first) + r, m(r, q));
        }
    }
    for (size_t i = 0; i < n; ++i)  // frames without terms stay put
      if (!H.count({i, i}))
        for (int r = 0; r < 6; ++r) trip.emplace_back(int(6 * i) + r, int(6 * i) + r, 1.0);
    Eigen::SparseMatrix<double> A(long(6 * n), long(6 * n));
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
    const Eigen::VectorXd delta = solver.info() == Eigen::Success ? Eigen::VectorXd(-solver.solve(g))
                                                                  : Eigen::VectorXd::Zero(long(6 * n));
    for (size_t i = 0; i < n; ++i) {
      if (!usable[i] || !delta.segment<6>(long(6 * i)).allFinite()) continue;
      Eigen::Vector3d w = delta.segment<3>(long(6 * i)), t = delta.segment<3>(long(6 * i + 3));
      const double max_step = core::deg_to_rad(options.max_step_deg);
      const double ang = w.norm();
      if (ang > max_step) {
        w *= max_step / ang;
        t *= max_step / ang;
      }
      if (t.norm() > gate / 2) t *= gate / 2 / t.norm();
      step_r[i] = core::so3::exp(w);
      step_t[i] = t;
      sum_step += core::rad_to_deg(w.norm());
    }
    // Every frame moves at once, then the mean rigid motion of the anchor points is undone
    // (the set keeps its place in the world).
    std::vector<Eigen::Vector3d> before, after;
    for (size_t i = 0; i < n; ++i) {
      if (!usable[i]) continue;
      for (const auto& x : anchor_points(pts[i])) before.push_back(pose[i] * x);
      apply(i, step_r[i], step_t[i]);
      for (const auto& x : anchor_points(pts[i])) after.push_back(pose[i] * x);
    }
    const core::Rigid3d gauge = rigid_fit(after, before);
    for (size_t i = 0; i < n; ++i)
      if (usable[i]) pose[i] = gauge * pose[i];
    // Frames that still do not overlap the others halfway through stop serving as targets.
    if (round == options.rounds / 2) {
      const double bound = options.min_inlier_fraction * core::upper_median(kept(inlier_fraction, usable));
      for (size_t i = 0; i < n; ++i)
        if (usable[i] && inlier_fraction[i] < bound) target_ok[i] = 0;
    }
    rep.round_gate.push_back(gate);
    rep.round_mean_step_deg.push_back(moved_frames ? sum_step / moved_frames : 0.0);
    rep.round_rmse.push_back(moved_frames ? sum_rmse / moved_frames : 0.0);
  }

  // The set back into the input's frame: the rigid fit of the refined anchor points to the input
  // poses' (recentring and the rounds may have turned the whole set; the pair poses do not care,
  // the output should not move without reason).
  {
    std::vector<Eigen::Vector3d> refined_pts, input_pts;
    for (size_t i = 0; i < n; ++i) {
      if (!usable[i]) continue;
      for (const auto& x : anchor_points(pts[i])) {
        refined_pts.push_back(pose[i] * x);
        input_pts.push_back(input.frames[i].world_from_cam * x);
      }
    }
    const core::Rigid3d back = rigid_fit(refined_pts, input_pts);
    for (size_t i = 0; i < n; ++i)
      if (usable[i]) pose[i] = back * pose[i];
  }

  // Final overlap at 3 x the last gate, against the median frame's (depth noise lowers every
  // frame's); diverged frames keep their input pose.
  build_trees(trees, world_n, view_dir);
  const double final_gate = 3 * radius * options.end_gate;
  for (size_t i = 0; i < n; ++i) {
    PoseRefineFrame& f = rep.frames[i];
    if (!usable[i]) continue;
    const Correspondences c = correspond(i, trees, world_n, neighbours_of(i, view_dir), final_gate);
    f.inlier_fraction = double(c.inliers) / double(pts[i].p.size());
    f.rmse = c.rmse;
    const PoseChange moved = pose_change(input.frames[i].world_from_cam, pose[i]);
    f.correction_deg = moved.deg;
    f.correction_m = moved.distance;
    inlier_fraction[i] = f.inlier_fraction;
  }
  const double median_fraction = core::upper_median(kept(inlier_fraction, usable));
  for (size_t i = 0; i < n; ++i) {
    PoseRefineFrame& f = rep.frames[i];
    if (!usable[i] || f.inlier_fraction < options.min_inlier_fraction * median_fraction ||
        f.inlier_fraction < options.min_inlier_absolute ||
        f.correction_deg > options.max_correction_deg) {
      f.diverged = true;
      pose[i] = input.frames[i].world_from_cam;
      ++rep.diverged;
    }
  }
  // Many frames diverged: the depth does not support a joint alignment (e.g. too noisy), so
  // nothing is changed.
  if (double(rep.diverged) >= options.max_diverged_fraction * double(n)) {
    rep.rejected = true;
    for (size_t i = 0; i < n; ++i) pose[i] = input.frames[i].world_from_cam;
  }
  rep.seconds = timer.seconds();
  if (report) *report = std::move(rep);
  return pose;
}

std::vector<RelativePosePrior> read_edge_priors(const std::filesystem::path& edges_json, const ReconInput& input,
                                                double weight) {
  const std::string file = edges_json.string();
  const nlohmann::json root = core::read_json_file(edges_json);
  if (!root.is_object() || root.value("format", std::string()) != "host3r.edges" || !root.contains("edges") ||
      !root["edges"].is_array())
    core::throw_input_error("{}: expected {{\"format\": \"host3r.edges\", \"edges\": [...]}}", file);
  std::map<int64_t, int> index;
  for (size_t i = 0; i < input.frames.size(); ++i) index[input.frames[i].id] = int(i);
  std::vector<RelativePosePrior> out;
  std::vector<double> weights;
  const auto& edges = root["edges"];
  for (size_t k = 0; k < edges.size(); ++k) {
    const auto& e = edges[k];
    const std::string where = fmt::format("{}: edges[{}]", file, k);
    try {
      if (!e.value("kept", false)) continue;
      const auto& q = e.at("cam_i_from_cam_j");
      const Eigen::Vector4d wxyz(q.at("qw").get<double>(), q.at("qx").get<double>(), q.at("qy").get<double>(),
                                 q.at("qz").get<double>());
      const double w = e.value("weight", 1.0);
      if (!wxyz.allFinite() || !(wxyz.norm() > 0.5 && wxyz.norm() < 2) || !std::isfinite(w) || w < 0)
        core::throw_input_error("{}: expected a unit quaternion and a finite weight >= 0", where);
      const auto a = index.find(e.at("i").get<int64_t>()), b = index.find(e.at("j").get<int64_t>());
      if (a == index.end() || b == index.end() || a->second == b->second) continue;
      RelativePosePrior p;
      p.a = a->second;
      p.b = b->second;
      p.a_from_b.rotation = core::so3::from_quaternion_wxyz(wxyz.normalized());
      p.rotation_only = true;
      p.weight = w;
      weights.push_back(w);
      out.push_back(p);
    } catch (const nlohmann::json::exception& ex) {
      core::throw_input_error("{}: expected keys i, j, kept, weight, cam_i_from_cam_j {{qw, qx, qy, qz}} ({})", where,
                              ex.what());
    }
  }
  double mean = 0;
  for (double w : weights) mean += w;
  mean = weights.empty() ? 1.0 : mean / double(weights.size());
  for (auto& p : out) p.weight = mean > 0 ? weight * p.weight / mean : 0.0;
  return out;
}

}  // namespace host3r::recon
