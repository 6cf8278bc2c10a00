#include "infer/translation_averaging.h"

#include "core/geometry/rigid3.h"
#include "core/geometry/so3.h"
#include "core/util/rng.h"
#include "infer/pair_graph.h"

#include <gtest/gtest.h>

#include <cstring>

namespace host3r::infer {
namespace {

struct TranslationProblem {
  std::vector<core::Rigid3d> world_from_cam;  // [0] = identity
  std::vector<Eigen::Matrix3d> rotations;
  std::vector<TranslationEdge> edges;
  std::vector<char> outlier;
};

TranslationProblem make_translation_problem(int n, const std::vector<std::pair<int, int>>& pairs, double noise, double outliers,
                     uint64_t seed, bool random_scale = false) {
  core::Rng rng(seed);
  TranslationProblem p;
  for (int i = 0; i < n; ++i) {
    core::Rigid3d t(core::so3::random_rotation(rng), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()));
    p.world_from_cam.push_back(t);
  }
  const core::Rigid3d anchor = p.world_from_cam[0].inverse();
  for (auto& t : p.world_from_cam) t = anchor * t;
  for (const auto& t : p.world_from_cam) p.rotations.push_back(t.rotation);
  for (const auto& [i, j] : pairs) {
    const core::Rigid3d cam_i_from_cam_j = p.world_from_cam[i].inverse() * p.world_from_cam[j];
    TranslationEdge e{i, j, cam_i_from_cam_j.translation, 1.0};
    const double len = e.translation.norm();
    const bool out = rng.bernoulli(outliers);
    if (out)
      e.translation = len * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    else
      e.translation += noise * len * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    if (random_scale) e.translation *= rng.uniform(0.3, 3.0);
    p.edges.push_back(e);
    p.outlier.push_back(out);
  }
  return p;
}

// Makes edge k the (exact, heaviest) reference of the per-edge scale mode.
void make_reference(TranslationProblem& p, int k) {
  const core::Rigid3d ref = p.world_from_cam[p.edges[k].i].inverse() * p.world_from_cam[p.edges[k].j];
  p.edges[k].translation = ref.translation;
  p.edges[k].weight = 2.0;
}

double max_center_error(const TranslationAveragingResult& r, const TranslationProblem& p) {
  double m = 0.0;
  for (size_t i = 0; i < p.world_from_cam.size(); ++i)
    m = std::max(m, (r.centers[i] - p.world_from_cam[i].translation).norm());
  return m;
}

TEST(TranslationAveraging, WithoutNoise) {
  const int n = 25;
  const TranslationProblem p = make_translation_problem(n, select_pairs(n, PairSelection::kWindow, 3), 0.0, 0.0, 1);
  const TranslationAveragingResult r = average_translations(n, p.rotations, p.edges);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT(max_center_error(r, p), 1e-9);
  EXPECT_EQ(r.centers[0], Eigen::Vector3d::Zero());
  for (double s : r.edge_scales) EXPECT_EQ(s, 1.0);
}

TEST(TranslationAveraging, PerEdgeScaleWithoutNoise) {
  // Every edge has an unknown scale except the reference (heaviest) one, which fixes the
  // global scale: positions and scales are recovered exactly.
  const int n = 12;
  TranslationProblem p = make_translation_problem(n, select_pairs(n, PairSelection::kComplete), 0.0, 0.0, 2, true);
  make_reference(p, 5);
  TranslationAveragingOptions o;
  o.scale = TranslationScale::kPerEdge;
  const TranslationAveragingResult r = average_translations(n, p.rotations, p.edges, o);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.reference_edge, 5);
  EXPECT_LT(max_center_error(r, p), 1e-9);
  for (size_t k = 0; k < p.edges.size(); ++k) EXPECT_LT(r.residuals[k], 1e-9);
}

TEST(TranslationAveraging, PerEdgeScaleNeedsParallelRigidity) {
  // A chain has one free scale per edge: not rigid, reported rather than returned.
  const int n = 5;
  const TranslationProblem p = make_translation_problem(n, select_pairs(n, PairSelection::kWindow, 1), 0.0, 0.0, 3);
  TranslationAveragingOptions o;
  o.scale = TranslationScale::kPerEdge;
  const TranslationAveragingResult r = average_translations(n, p.rotations, p.edges, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("singular"), std::string::npos);
}

TEST(TranslationAveraging, WithNoiseAndOutliers) {
  // Complete graph of 20, 1% noise, 30% of the edges with a random direction. Stated tolerance:
  // every centre within 2% of the scene size with Geman-McClure IRLS.
  const int n = 20;
  const TranslationProblem p = make_translation_problem(n, select_pairs(n, PairSelection::kComplete), 0.01, 0.3, 4);
  double size = 0.0;
  for (const auto& a : p.world_from_cam)
    for (const auto& b : p.world_from_cam) size = std::max(size, (a.translation - b.translation).norm());
  TranslationAveragingOptions o;
  o.robust = RobustKernel::kGemanMcClure;
  const TranslationAveragingResult r = average_translations(n, p.rotations, p.edges, o);
  ASSERT_TRUE(r.ok);
  EXPECT_LT(max_center_error(r, p), 0.02 * size);
  const TranslationAveragingResult plain = average_translations(n, p.rotations, p.edges);
  EXPECT_GT(max_center_error(plain, p), 0.02 * size);
}

TEST(TranslationAveraging, PerEdgeScaleWithNoise) {
  // Unknown per-edge scales (0.3x .. 3x) and 1% noise, complete graph of 20, no outliers.
  // Stated tolerance: centres within 2% of the scene size after fitting the one global scale
  // (set by the reference edge's own noise). Per-edge scale together with corrupted edges is
  // not claimed: the projected residuals let a corrupted direction pull the solution in.
  const int n = 20;
  TranslationProblem p = make_translation_problem(n, select_pairs(n, PairSelection::kComplete), 0.01, 0.0, 4, true);
  make_reference(p, 0);
  double size = 0.0;
  for (const auto& a : p.world_from_cam)
    for (const auto& b : p.world_from_cam) size = std::max(size, (a.translation - b.translation).norm());
  TranslationAveragingOptions o;
  o.scale = TranslationScale::kPerEdge;
  const TranslationAveragingResult scaled = average_translations(n, p.rotations, p.edges, o);
  ASSERT_TRUE(scaled.ok);
  EXPECT_EQ(scaled.reference_edge, 0);
  double num = 0.0, den = 0.0;
  for (int i = 0; i < n; ++i) {
    num += scaled.centers[i].dot(p.world_from_cam[i].translation);
    den += scaled.centers[i].squaredNorm();
  }
  const double s = num / den;
  EXPECT_NEAR(s, 1.0, 0.05);
  double err = 0.0;
  for (int i = 0; i < n; ++i) err = std::max(err, (s * scaled.centers[i] - p.world_from_cam[i].translation).norm());
  EXPECT_LT(err, 0.02 * size);
}

TEST(TranslationAveraging, DeterministicSeed) {
  const int n = 10;
  auto run = [&] {
    const TranslationProblem p = make_translation_problem(n, select_pairs(n, PairSelection::kComplete), 0.02, 0.2, 5);
    TranslationAveragingOptions o;
    o.robust = RobustKernel::kHuber;
    return average_translations(n, p.rotations, p.edges, o).centers;
  };
  const auto a = run(), b = run();
  for (int i = 0; i < n; ++i) EXPECT_EQ(0, std::memcmp(a[i].data(), b[i].data(), sizeof(double) * 3));
}

}  // namespace
}  // namespace host3r::infer
