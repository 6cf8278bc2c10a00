#include "eval/recon_metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>

#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "eval/convex_hull.h"
#include "eval/mesh_sampling.h"
#include "core/geometry/nearest_neighbors.h"
#include "eval/oriented_box.h"

namespace host3r::eval {
namespace {

// Icosphere of the given radius (subdivided icosahedron, vertices projected to the sphere).
core::TriangleMesh icosphere(double radius, int subdivisions, Eigen::Vector3d scale = Eigen::Vector3d::Ones()) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> nf;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      nf.insert(nf.end(), {{tri[0], a, c}, {tri[1], b, a}, {tri[2], c, b}, {a, b, c}});
    }
    f = std::move(nf);
  }
  core::TriangleMesh m;
  for (const auto& p : v) m.vertices.push_back((radius * p.cwiseProduct(scale)).cast<float>());
  m.faces = f;
  m.name = "icosphere";
  return m;
}

// 30k samples (spacing ~1 mm on the 5 cm spheres) keep the tests quick; the tolerances below
// allow for it. IdenticalMeshesArePerfect runs the protocol's 100k.
ReconEvalOptions fast_options() {
  ReconEvalOptions o;
  o.num_samples = 30000;
  o.normal_consistency = false;
  return o;
}

TEST(ConvexHull, RandomPointsAreEnclosedAndEulerHolds) {
  core::Rng rng(1);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 2000; ++i) pts.emplace_back(rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(0, 0.5));
  const auto hull = convex_hull_3d(pts);
  ASSERT_FALSE(hull.degenerate);
  const int64_t v = static_cast<int64_t>(hull.vertex_indices.size());
  const int64_t f = static_cast<int64_t>(hull.faces.size());
  EXPECT_EQ(v - 3 * f / 2 + f, 2);  // Euler for a closed triangulated sphere
  for (size_t k = 0; k < hull.faces.size(); ++k) {
    const double d = hull.normals[k].dot(pts[static_cast<size_t>(hull.faces[k][0])]);
    for (const auto& p : pts) EXPECT_LE(hull.normals[k].dot(p) - d, 1e-9);
  }
}

TEST(ConvexHull, CubeCornersAndFlatInput) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  pts.emplace_back(0.5, 0.5, 0.5);
  pts.emplace_back(0.5, 0.5, 1.0);  // on a face: not a hull vertex
  const auto hull = convex_hull_3d(pts);
  EXPECT_EQ(hull.vertex_indices.size(), 8u);
  std::vector<Eigen::Vector3d> flat = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  EXPECT_TRUE(convex_hull_3d(flat).degenerate);
  const auto h2 = convex_hull_2d({{0, 0}, {2, 0}, {1, 1}, {2, 2}, {0, 2}, {1, 0}});
  EXPECT_EQ(h2.size(), 4u);
}

TEST(OrientedBox, RecoversRotatedBox) {
  core::Rng rng(2);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d half(0.3, 0.1, 0.05), c(1, 2, 3);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d u(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    u[static_cast<Eigen::Index>(i % 3)] = (i % 2) ? 1.0 : -1.0;  // on the surface
    pts.push_back(r * u.cwiseProduct(half) + c);
  }
  const auto box = oriented_bounds(pts);
  EXPECT_NEAR(box.volume(), 8 * half.prod(), 1e-9);
  EXPECT_LT((box.center - c).norm(), 1e-9);
  Eigen::Vector3d e = box.extents;
  std::sort(e.data(), e.data() + 3);
  EXPECT_NEAR(e[0], 0.1, 1e-9);
  EXPECT_NEAR(e[1], 0.2, 1e-9);
  EXPECT_NEAR(e[2], 0.6, 1e-9);
  EXPECT_NEAR(box.axes.determinant(), 1.0, 1e-12);
  for (const auto& p : pts) EXPECT_TRUE((box.to_box(p).cwiseAbs().array() <= 0.5 * box.extents.array() + 1e-9).all());
}

TEST(Sampling, UniformByAreaAndDeterministic) {
  core::TriangleMesh m;
  // Two triangles: areas 1 and 3.
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {10, 0, 0}, {13, 0, 0}, {10, 2, 0}};
  m.faces = {{0, 1, 2}, {3, 4, 5}};
  const MeshD d = to_double(m);
  const auto s = sample_surface(d, 40000, 7, 0);
  ASSERT_EQ(s.points.size(), 40000u);
  int64_t on_second = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    on_second += s.faces[i] == 1;
    const auto& p = s.points[i];
    const Eigen::Vector3d o = s.faces[i] == 0 ? Eigen::Vector3d(0, 0, 0) : Eigen::Vector3d(10, 0, 0);
    const double w = s.faces[i] == 0 ? 1.0 : 3.0;
    EXPECT_GE(p.y(), 0.0);
    EXPECT_LE((p.x() - o.x()) / w + p.y() / 2.0, 1.0 + 1e-12);  // inside the triangle
  }
  EXPECT_NEAR(static_cast<double>(on_second) / 40000.0, 0.75, 0.01);
  const auto again = sample_surface(d, 40000, 7, 0);
  EXPECT_EQ(again.points[12345], s.points[12345]);
}

TEST(NearestNeighbors, MatchesBruteForce) {
  core::Rng rng(3);
  std::vector<Eigen::Vector3d> pts, queries;
  for (int i = 0; i < 500; ++i) pts.emplace_back(rng.normal(), rng.normal(), rng.normal());
  for (int i = 0; i < 200; ++i) queries.emplace_back(rng.normal(), rng.normal(), rng.normal());
  const core::PointKdTree tree(pts);
  const auto hits = tree.nearest_all(queries);
  for (size_t q = 0; q < queries.size(); ++q) {
    double best = 1e300;
    for (const auto& p : pts) best = std::min(best, (p - queries[q]).norm());
    EXPECT_DOUBLE_EQ(hits[q].distance, best);
  }
}

TEST(ReconMetrics, IdenticalMeshesArePerfect) {
  const auto sphere = icosphere(0.05, 4);
  const auto r = evaluate_reconstruction(sphere, sphere);
  EXPECT_LT(r.accuracy_cm, 0.05);
  EXPECT_LT(r.completion_cm, 0.05);
  EXPECT_DOUBLE_EQ(r.fscore_percent, 100.0);
  EXPECT_GT(r.normal_consistency_percent, 99.0);
  EXPECT_EQ(r.pred_faces_after_crop, r.pred_faces);
  EXPECT_TRUE(r.deviations.empty());
}

TEST(ReconMetrics, ConcentricSpheresAccuracyAndCompletionEqualGap) {
  const double radius = 0.05;
  for (const double gap : {0.003, 0.008}) {
    // Prediction inside (the GT box of radius + gap holds it whole).
    const auto pred = icosphere(radius, 4);
    const auto gt = icosphere(radius + gap, 4);
    const auto r = evaluate_reconstruction(pred, gt, fast_options());
    // Sampling spacing ~0.6 mm adds < 0.1 mm on average to a 3-8 mm gap; facets shift it by ~0.01 mm.
    EXPECT_NEAR(r.accuracy_cm, gap * 100.0, 0.01) << gap;
    EXPECT_NEAR(r.completion_cm, gap * 100.0, 0.01) << gap;
    if (gap < 0.005) {
      EXPECT_DOUBLE_EQ(r.fscore_percent, 100.0);
      EXPECT_DOUBLE_EQ(r.completion_ratio_percent, 100.0);
      EXPECT_DOUBLE_EQ(r.precision_percent, 100.0);
    } else {
      EXPECT_DOUBLE_EQ(r.fscore_percent, 0.0);
    }
  }
}

TEST(ReconMetrics, HalfSphereHasHalfCompletionRatio) {
  const double radius = 0.1;
  const auto gt = icosphere(radius, 4);
  core::TriangleMesh half = gt;
  half.faces.clear();
  for (const auto& f : gt.faces) {
    if (gt.vertices[f[0]].z() + gt.vertices[f[1]].z() + gt.vertices[f[2]].z() > 0) half.faces.push_back(f);
  }
  ReconEvalOptions o = fast_options();
  o.num_samples = 100000;  // spacing ~1 mm on this larger sphere
  const auto r = evaluate_reconstruction(half, gt, o);
  // 50% plus the GT band within 5 mm below the rim: ~ 5 mm / (2 r) = 2.5%.
  EXPECT_GT(r.completion_ratio_percent, 50.0);
  EXPECT_LT(r.completion_ratio_percent, 54.0);
  EXPECT_DOUBLE_EQ(r.precision_percent, 100.0);
  const double p = 1.0, rc = r.completion_ratio_percent / 100.0;
  EXPECT_NEAR(r.fscore_percent, 100.0 * 2 * p * rc / (p + rc), 1e-9);
}

TEST(ReconMetrics, CropDropsGeometryOutsideTheEnlargedBox) {
  const auto gt = icosphere(0.05, 3);
  core::TriangleMesh pred = icosphere(0.05, 3);
  // A far-away extra triangle (a floater) is cropped; it must not change the result.
  const int base = static_cast<int>(pred.vertices.size());
  pred.vertices.insert(pred.vertices.end(), {{0.5f, 0, 0}, {0.6f, 0, 0}, {0.5f, 0.1f, 0}});
  pred.faces.emplace_back(base, base + 1, base + 2);
  const auto r = evaluate_reconstruction(pred, gt, fast_options());
  EXPECT_EQ(r.pred_faces_after_crop, r.pred_faces - 1);
  EXPECT_DOUBLE_EQ(r.precision_percent, 100.0);
}

TEST(ReconMetrics, SimilarityBringsPredictionIntoGtFrame) {
  const auto gt = icosphere(0.05, 4);
  core::TriangleMesh pred = gt;
  core::Sim3d gt_from_pred;
  gt_from_pred.scale = 0.25;
  gt_from_pred.rotation = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  gt_from_pred.translation = {0.1, -0.2, 0.3};
  const core::Sim3d pred_from_gt = gt_from_pred.inverse();
  for (auto& v : pred.vertices) v = (pred_from_gt * Eigen::Vector3d(v.cast<double>())).cast<float>();
  ReconEvalOptions o = fast_options();
  o.pred_to_gt = gt_from_pred;
  const auto r = evaluate_reconstruction(pred, gt, o);
  EXPECT_DOUBLE_EQ(r.fscore_percent, 100.0);
  EXPECT_LT(r.accuracy_cm, 0.1);
}

TEST(Icp, RecoversSmallRigidOffset) {
  const auto shape = icosphere(1.0, 4, Eigen::Vector3d(0.08, 0.05, 0.03));
  std::vector<Eigen::Vector3d> target;
  for (const auto& v : shape.vertices) target.push_back(v.cast<double>());
  const Eigen::Matrix3d r = Eigen::AngleAxisd(4.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.01, -0.005, 0.004);
  std::vector<Eigen::Vector3d> source;
  for (const auto& p : target) source.push_back(r * p + t);
  IcpOptions o;
  o.max_iterations = 100;
  const auto res = icp_point_to_point(source, target, o);
  const Eigen::Matrix3d r_est = res.target_from_source.topLeftCorner<3, 3>();
  const Eigen::Vector3d t_est = res.target_from_source.topRightCorner<3, 1>();
  EXPECT_LT(core::so3::geodesic_distance(r_est, r.transpose()) * 180.0 / M_PI, 0.05);
  EXPECT_LT((t_est + r.transpose() * t).norm(), 2e-4);
  EXPECT_GT(res.fitness, 0.999);
  EXPECT_LT(res.inlier_rmse, 2e-4);
}

TEST(ReconMetrics, IcpOptionRemovesRigidOffset) {
  const auto gt = icosphere(1.0, 4, Eigen::Vector3d(0.08, 0.05, 0.03));
  core::TriangleMesh pred = gt;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto& v : pred.vertices) v = (r * v.cast<double>() + Eigen::Vector3d(0.01, 0.006, -0.004)).cast<float>();
  ReconEvalOptions o = fast_options();
  const auto without = evaluate_reconstruction(pred, gt, o);
  o.icp = true;
  o.icp_options.max_iterations = 100;
  const auto with = evaluate_reconstruction(pred, gt, o);
  EXPECT_TRUE(with.icp_applied);
  EXPECT_LT(without.fscore_percent, 70.0);
  EXPECT_GT(with.fscore_percent, 99.0);
}

TEST(ReconMetrics, AggregateCountsMissingMeshes) {
  const auto sphere = icosphere(0.05, 3);
  const auto a = evaluate_reconstruction(sphere, sphere, fast_options(), "a");
  const auto agg = aggregate_reconstructions({a, missing_reconstruction("b")});
  EXPECT_EQ(agg.num_with_mesh, 1);
  EXPECT_DOUBLE_EQ(agg.reconstruction_rate_percent, 50.0);
  EXPECT_DOUBLE_EQ(agg.fscore_percent, a.fscore_percent);
  ASSERT_FALSE(agg.deviations.empty());  // 30k samples is named
}

TEST(ReconMetrics, BadFaceIndexIsInputError) {
  auto m = icosphere(0.05, 1);
  auto bad = m;
  bad.faces[0][1] = 100000;
  EXPECT_THROW(evaluate_reconstruction(bad, m), core::InputError);
}

}  // namespace
}  // namespace host3r::eval
