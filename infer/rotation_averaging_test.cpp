#include "infer/rotation_averaging.h"

#include "core/geometry/so3.h"
#include "core/util/rng.h"
#include "infer/pair_graph.h"

#include <gtest/gtest.h>

#include <cstring>
#include <numbers>

namespace host3r::infer {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Problem {
  std::vector<Eigen::Matrix3d> gt;  // world_from_cam, gt[0] = I (the solver's gauge)
  std::vector<RotationEdge> edges;
  std::vector<char> outlier;
};

Problem make_problem(int n, const std::vector<std::pair<int, int>>& pairs, double sigma_deg,
                     double outlier_fraction, uint64_t seed) {
  core::Rng rng(seed);
  Problem p;
  p.gt.resize(n);
  for (auto& r : p.gt) r = core::so3::random_rotation(rng);
  const Eigen::Matrix3d r0t = p.gt[0].transpose();
  for (auto& r : p.gt) r = r0t * r;
  for (const auto& [i, j] : pairs) {
    RotationEdge e{i, j, p.gt[i].transpose() * p.gt[j], 1.0};
    const bool out = rng.bernoulli(outlier_fraction);
    if (out)
      e.rotation = core::so3::random_rotation(rng);
    else if (sigma_deg > 0.0)
      e.rotation = e.rotation * core::so3::random_perturbation(rng, sigma_deg * kDeg);
    p.edges.push_back(e);
    p.outlier.push_back(out);
  }
  return p;
}

double max_error_deg(const std::vector<Eigen::Matrix3d>& a, const std::vector<Eigen::Matrix3d>& b) {
  double m = 0.0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, core::so3::geodesic_distance(a[i], b[i]));
  return m / kDeg;
}

// Max error after the best global rotation G (min sum |G a_i - b_i|^2): the gauge-free error.
double aligned_error_deg(const std::vector<Eigen::Matrix3d>& a, const std::vector<Eigen::Matrix3d>& b) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < a.size(); ++i) m += b[i] * a[i].transpose();
  const Eigen::Matrix3d g = core::so3::project_to_rotation(m);
  std::vector<Eigen::Matrix3d> ga(a.size());
  for (size_t i = 0; i < a.size(); ++i) ga[i] = g * a[i];
  return max_error_deg(ga, b);
}

TEST(RotationAveraging, WithoutNoise) {
  const int n = 15;
  const Problem p = make_problem(n, select_pairs(n, PairSelection::kWindow, 3), 0.0, 0.0, 1);
  EXPECT_LT(max_error_deg(chordal_rotations(n, p.edges), p.gt) * kDeg, 1e-9);
  EXPECT_LT(max_error_deg(spanning_tree_rotations(n, p.edges), p.gt) * kDeg, 1e-9);
  // Shonan from a poor start (random rotations) still reaches the global optimum.
  core::Rng rng(2);
  std::vector<Eigen::Matrix3d> start(n);
  for (auto& r : start) r = core::so3::random_rotation(rng);
  const ShonanResult s = shonan_averaging(n, p.edges, start);
  EXPECT_TRUE(s.certified);
  EXPECT_GE(s.lambda_min, -1e-9);
  EXPECT_LT(max_error_deg(s.rotations, p.gt) * kDeg, 1e-9);
  EXPECT_LT(s.cost, 1e-18);
}

TEST(RotationAveraging, CertificateHoldsOnNoisyInstances) {
  const int n = 30;
  const Problem p = make_problem(n, select_pairs(n, PairSelection::kWindow, 4), 3.0, 0.0, 3);
  const std::vector<Eigen::Matrix3d> chordal = chordal_rotations(n, p.edges);
  const ShonanResult s = shonan_averaging(n, p.edges, chordal);
  EXPECT_TRUE(s.certified) << s.lambda_min;
  EXPECT_GE(s.lambda_min, -1e-4);
  EXPECT_EQ(s.p, 3);  // the relaxation is tight at this noise level
  EXPECT_LE(s.cost, rotation_cost(p.edges, chordal) + 1e-9);
  EXPECT_NEAR(s.cost, s.relaxed_cost, 1e-6 * s.cost);
  EXPECT_LT(aligned_error_deg(s.rotations, p.gt), 5.0);
  // The certificate recomputed from the returned rotations (p = 3) holds too.
  Eigen::MatrixXd y(3, 3 * n);
  for (int i = 0; i < n; ++i) y.middleCols(3 * i, 3) = s.rotations[i];
  EXPECT_GE(certificate_lambda_min(n, p.edges, y), -1e-4);
}

TEST(RotationAveraging, LanczosMatchesDenseCertificate) {
  const int n = 40;
  const Problem p = make_problem(n, select_pairs(n, PairSelection::kWindow, 3), 3.0, 0.0, 4);
  const ShonanResult s = shonan_averaging(n, p.edges, chordal_rotations(n, p.edges));
  Eigen::MatrixXd y(3, 3 * n);
  for (int i = 0; i < n; ++i) y.middleCols(3 * i, 3) = s.rotations[i];
  // A perturbed (non-optimal) Y has a clearly negative lambda_min; both solvers agree.
  core::Rng rng(5);
  for (int i = 0; i < n; ++i)
    y.middleCols(3 * i, 3) = Eigen::Matrix3d(y.middleCols(3 * i, 3)) * core::so3::random_perturbation(rng, 0.3);
  const double dense = certificate_lambda_min(n, p.edges, y, 100000);
  const double lanczos = certificate_lambda_min(n, p.edges, y, 0);
  EXPECT_NEAR(dense, lanczos, 1e-6 * std::max(1.0, std::abs(dense)));
}

TEST(RotationAveraging, DetectsPlantedLocalMinimum) {
  // A cycle with consistent identity measurements; the start winds once around the z axis.
  // At p = 3 the optimiser stays on the twisted critical point and the certificate fails;
  // the staircase escapes it and certifies the true (identity) solution.
  const int n = 16;
  std::vector<RotationEdge> edges;
  for (int i = 0; i < n; ++i) edges.push_back({i, (i + 1) % n, Eigen::Matrix3d::Identity(), 1.0});
  std::vector<Eigen::Matrix3d> twisted(n);
  for (int i = 0; i < n; ++i) twisted[i] = core::so3::exp(Eigen::Vector3d(0, 0, 2 * std::numbers::pi * i / n));
  ShonanOptions flat;
  flat.p_max = 3;
  const ShonanResult stuck = shonan_averaging(n, edges, twisted, flat);
  EXPECT_FALSE(stuck.certified);
  EXPECT_LT(stuck.lambda_min, -1e-3);
  EXPECT_GT(stuck.cost, 1.0);
  const ShonanResult s = shonan_averaging(n, edges, twisted);
  EXPECT_TRUE(s.certified);
  EXPECT_GT(s.p, 3);
  EXPECT_LT(s.cost, 1e-12);
  const std::vector<Eigen::Matrix3d> identity(n, Eigen::Matrix3d::Identity());
  EXPECT_LT(max_error_deg(s.rotations, identity), 1e-5);
}

TEST(RotationAveraging, WithNoiseAndOutliers) {
  // Complete graph, 2 deg noise per axis, 30% of the edges replaced by random rotations.
  // Stated tolerance: every rotation within 2 deg (after the global gauge rotation) with the
  // cycle-consistent tree + Geman-McClure IRLS; plain least squares fails.
  const int n = 20;
  const Problem p = make_problem(n, select_pairs(n, PairSelection::kComplete), 2.0, 0.3, 6);
  RotationAveragingOptions o;
  o.robust = RobustKernel::kGemanMcClure;
  const RotationAveragingResult r = average_rotations(n, p.edges, o);
  EXPECT_LT(aligned_error_deg(r.rotations, p.gt), 2.0);
  ASSERT_TRUE(r.shonan_run);
  EXPECT_TRUE(r.shonan.certified);
  // Outliers end with small weights, inliers near 1.
  for (size_t k = 0; k < p.edges.size(); ++k) {
    if (p.outlier[k] && r.residual_deg[k] > 20.0) {
      EXPECT_LT(r.edge_weights[k], 0.01);
    }
    if (!p.outlier[k]) {
      EXPECT_GT(r.edge_weights[k], 0.05);
    }
  }
  RotationAveragingOptions plain;
  plain.init = RotationInit::kChordal;
  EXPECT_GT(aligned_error_deg(average_rotations(n, p.edges, plain).rotations, p.gt), 2.0);
  // The weight-only spanning tree lets outliers in; the cycle-consistent tree does not.
  EXPECT_GT(aligned_error_deg(spanning_tree_rotations(n, p.edges), p.gt), 20.0);
  EXPECT_LT(aligned_error_deg(consistent_tree_rotations(n, p.edges), p.gt), 10.0);
  // Huber IRLS from the same start: a softer kernel, a looser stated tolerance.
  RotationAveragingOptions huber;
  huber.robust = RobustKernel::kHuber;
  EXPECT_LT(aligned_error_deg(average_rotations(n, p.edges, huber).rotations, p.gt), 4.0);
}

// Sizes past BlockSystem's small-system limit, so that IRLS re-solves run conjugate gradients
// from the previous solution, on dense and on sparse storage.
TEST(RotationAveraging, LargeCompleteGraph) {
  // Dense storage; stated tolerance as in WithNoiseAndOutliers (2 deg with Geman-McClure).
  const int n = 210;
  const Problem p = make_problem(n, select_pairs(n, PairSelection::kComplete), 2.0, 0.3, 11);
  RotationAveragingOptions o;
  o.robust = RobustKernel::kGemanMcClure;
  const RotationAveragingResult r = average_rotations(n, p.edges, o);
  EXPECT_LT(aligned_error_deg(r.rotations, p.gt), 2.0);
  EXPECT_TRUE(r.shonan.certified);
}

TEST(RotationAveraging, LargeWindowGraph) {
  // Sparse storage (fill < 5%). A chain-like graph drifts (about 4 deg end to end at 1 deg
  // noise): the check is that the Huber IRLS run reaches the certified least-squares optimum,
  // which it equals here since no edge is an outlier.
  const int n = 205;  // chordal system 612 unknowns, fill 4.4%
  const Problem p = make_problem(n, select_pairs(n, PairSelection::kWindow, 4), 1.0, 0.0, 12);
  RotationAveragingOptions o;
  o.robust = RobustKernel::kHuber;
  const RotationAveragingResult r = average_rotations(n, p.edges, o);
  EXPECT_TRUE(r.shonan.certified);
  RotationAveragingOptions plain;
  plain.init = RotationInit::kChordal;
  const RotationAveragingResult least_squares = average_rotations(n, p.edges, plain);
  EXPECT_TRUE(least_squares.shonan.certified);
  EXPECT_NEAR(aligned_error_deg(r.rotations, p.gt), aligned_error_deg(least_squares.rotations, p.gt), 0.05);
  EXPECT_LT(aligned_error_deg(r.rotations, p.gt), 6.0);
}

TEST(RotationAveraging, TriangleVotesSplitOverThreads) {
  // 41,905 edges: enough for the votes to split over threads; same stated tolerance as the
  // consistent tree in WithNoiseAndOutliers (with 10 triangles per edge, to keep the sanitizer
  // build fast), and identical results run to run.
  const int n = 290;
  const Problem p = make_problem(n, select_pairs(n, PairSelection::kComplete), 2.0, 0.3, 13);
  const std::vector<Eigen::Matrix3d> a = consistent_tree_rotations(n, p.edges, 10.0, 10);
  EXPECT_LT(aligned_error_deg(a, p.gt), 10.0);
  const std::vector<Eigen::Matrix3d> b = consistent_tree_rotations(n, p.edges, 10.0, 10);
  for (int i = 0; i < n; ++i) EXPECT_EQ(0, std::memcmp(a[i].data(), b[i].data(), sizeof(double) * 9));
}

TEST(RotationAveraging, DeterministicSeed) {
  const int n = 12;
  auto run = [&] {
    const Problem p = make_problem(n, select_pairs(n, PairSelection::kComplete), 3.0, 0.2, 7);
    RotationAveragingOptions o;
    o.robust = RobustKernel::kGemanMcClure;
    return average_rotations(n, p.edges, o).rotations;
  };
  const auto a = run(), b = run();
  for (int i = 0; i < n; ++i) EXPECT_EQ(0, std::memcmp(a[i].data(), b[i].data(), sizeof(double) * 9));
}

}  // namespace
}  // namespace host3r::infer
