#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "eval/recon_metrics.h"
#include "recon/frame_ops.h"
#include "recon/marching_cubes.h"
#include "recon/mesh_export.h"
#include "recon/recon_input.h"
#include "recon/testing/sphere_scene.h"
#include "recon/tsdf.h"
#include "recon/visual_hull.h"

namespace host3r::recon {
namespace {

VoxelGrid sphere_grid(double radius, int n) {
  const double voxel = 3.0 * radius / n;
  VoxelGrid g(Eigen::Vector3i::Constant(n + 1), Eigen::Vector3d::Constant(-1.5 * radius), voxel, 0.0f);
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) g.at(i, j, k) = float(g.point(i, j, k).norm() - radius);
  return g;
}

// Every edge shared by exactly two faces, with opposite directions (closed, consistently oriented).
bool closed_and_oriented(const core::TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
  for (const auto& [e, count] : directed)
    if (count != 1 || directed.count({e.second, e.first}) != 1) return false;
  return true;
}

double signed_volume(const core::TriangleMesh& m) {
  double v = 0;
  for (const auto& f : m.faces)
    v += m.vertices[f[0]].cast<double>().dot(m.vertices[f[1]].cast<double>().cross(m.vertices[f[2]].cast<double>())) / 6;
  return v;
}

eval::ReconResult score(const core::TriangleMesh& pred, const core::TriangleMesh& gt) {
  eval::ReconEvalOptions opt;
  opt.num_samples = 20000;
  opt.normal_consistency = false;
  return eval::evaluate_reconstruction(pred, gt, opt, "test");
}

TEST(MarchingCubes, EveryCaseTrianglesCrossingEdges) {
  for (int config = 0; config < 256; ++config) {
    const auto& tris = marching_cubes_case(config);
    if (config == 0 || config == 255) EXPECT_TRUE(tris.empty());
    else EXPECT_FALSE(tris.empty()) << config;
    for (const auto& t : tris)
      for (int e : t) {
        const auto c = marching_cubes_edge(e);
        EXPECT_NE((config >> c[0]) & 1, (config >> c[1]) & 1) << "config " << config << " edge " << e;
      }
  }
  // One inside corner: one triangle; two opposite corners of a face (ambiguous, separated): two.
  EXPECT_EQ(marching_cubes_case(1).size(), 1u);
  EXPECT_EQ(marching_cubes_case(1 | 8).size(), 2u);
  // Four corners of a face: a quad, fanned into two triangles.
  EXPECT_EQ(marching_cubes_case(1 | 2 | 4 | 8).size(), 2u);
}

TEST(MarchingCubes, SphereIsClosedOrientedAndAccurate) {
  const double r = 0.05;
  const VoxelGrid g = sphere_grid(r, 40);
  const core::TriangleMesh m = marching_cubes(g);
  ASSERT_GT(m.faces.size(), 1000u);
  EXPECT_TRUE(closed_and_oriented(m));
  double max_err = 0, min_normal_dot = 1;
  for (size_t v = 0; v < m.vertices.size(); ++v) {
    const Eigen::Vector3d p = m.vertices[v].cast<double>();
    max_err = std::max(max_err, std::abs(p.norm() - r));
    min_normal_dot = std::min(min_normal_dot, m.normals[v].cast<double>().dot(p.normalized()));
  }
  EXPECT_LT(max_err, 0.05 * g.voxel);  // linear interpolation of an exact distance field
  EXPECT_GT(min_normal_dot, 0.99);
  const double v = signed_volume(m), exact = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(v / exact, 1.0, 0.01);  // positive: faces counter-clockwise seen from outside
}

TEST(MarchingCubes, RandomFieldsGiveClosedSurfaces) {
  // Random signs exercise the ambiguous faces; away from the border every surface is closed.
  core::Rng rng(7, 0);
  for (int trial = 0; trial < 5; ++trial) {
    VoxelGrid g(Eigen::Vector3i::Constant(12), Eigen::Vector3d::Zero(), 1.0, 1.0f);
    for (int k = 1; k < 11; ++k)
      for (int j = 1; j < 11; ++j)
        for (int i = 1; i < 11; ++i) g.at(i, j, k) = float(rng.uniform() - 0.5);
    const core::TriangleMesh m = marching_cubes(g);
    ASSERT_FALSE(m.faces.empty());
    EXPECT_TRUE(closed_and_oriented(m)) << trial;
  }
}

TEST(MarchingCubes, UnknownSamplesProduceNoTriangles) {
  VoxelGrid g = sphere_grid(0.05, 20);
  for (int k = 0; k <= 20; ++k)
    for (int j = 0; j <= 20; ++j)
      for (int i = 0; i <= 10; ++i) g.at(i, j, k) = std::numeric_limits<float>::quiet_NaN();
  const core::TriangleMesh m = marching_cubes(g);
  ASSERT_FALSE(m.faces.empty());
  for (const auto& v : m.vertices) EXPECT_GT(v.x(), g.point(10, 0, 0).x() - 1e-6);
}

TEST(FrameOps, SignedDistanceMatchesBruteForce) {
  core::Rng rng(3, 0);
  const int w = 23, h = 17;
  std::vector<uint8_t> mask(w * h, 0);
  for (auto& m : mask) m = rng.uniform() < 0.1 ? 1 : 0;
  const auto sd = signed_distance_2d(mask, w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool in = mask[y * w + x];
      double best = 1e9;
      for (int yy = 0; yy < h; ++yy)
        for (int xx = 0; xx < w; xx++)
          if (bool(mask[yy * w + xx]) != in) best = std::min(best, std::hypot(x - xx, y - yy));
      EXPECT_NEAR(sd[y * w + x], in ? -(best - 0.5) : best - 0.5, 1e-4) << x << "," << y;
    }
}

TEST(FrameOps, RenderDepthOfSphereMatchesRayCast) {
  testing::SphereScene s;
  const ReconInput in = testing::make_sphere_input(s);
  const auto& f = in.frames[0];
  const auto z = render_depth(testing::sphere_mesh(s), f.camera, f.world_from_cam.inverse());
  int both = 0, mismatch = 0;
  for (size_t i = 0; i < z.size(); ++i) {
    const bool hit = std::isfinite(z[i]);
    if (hit && f.depth[i] > 0) {
      ++both;
      EXPECT_NEAR(z[i], f.depth[i], 1.5e-3);
    } else if (hit != (f.depth[i] > 0)) {
      ++mismatch;  // silhouette pixels of the polygonal sphere
    }
  }
  EXPECT_GT(both, 500);
  EXPECT_LT(mismatch, both / 10);
}

TEST(VisualHull, SphereFromMasks) {
  testing::SphereScene s;
  ReconInput in = testing::make_sphere_input(s);
  for (auto& f : in.frames) f.depth.clear();  // the cone bounds path
  VisualHullOptions opt;
  opt.resolution = 64;
  VisualHullStats st;
  const core::TriangleMesh m = visual_hull(in, opt, &st);
  EXPECT_GE(st.levels, 2);
  EXPECT_LT(st.evaluated_points, 3 * st.final_points / 4);  // coarse to fine skips most samples
  EXPECT_TRUE(closed_and_oriented(m));
  const auto r = score(m, testing::sphere_mesh(s));
  // 12 views: the hull is the sphere plus thin wedges between the silhouette cones.
  EXPECT_GT(r.fscore_percent, 85.0) << r.accuracy_cm << " " << r.completion_cm;
  EXPECT_LT(r.completion_cm, 0.2);
  ASSERT_EQ(m.colors.size(), m.vertices.size());
  // Colours encode the normal: check a few against the analytic normal.
  double err = 0;
  for (size_t v = 0; v < m.vertices.size(); v += 97) {
    const Eigen::Vector3d n = (m.vertices[v].cast<double>() - s.centre).normalized();
    err = std::max(err, (m.colors[v].cast<double>() - (0.5 * n.array() + 0.5).matrix()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(err, 0.15);
}

TEST(Tsdf, SphereFromDepth) {
  testing::SphereScene s;
  const ReconInput in = testing::make_sphere_input(s);
  TsdfOptions opt;
  opt.resolution = 64;
  TsdfStats st;
  const core::TriangleMesh m = tsdf_fusion(in, opt, &st);
  EXPECT_FALSE(st.confidence_used);
  const auto r = score(m, testing::sphere_mesh(s));
  EXPECT_GT(r.fscore_percent, 97.0) << r.accuracy_cm << " " << r.completion_cm;
  EXPECT_LT(r.accuracy_cm, 0.1);
}

TEST(Tsdf, ConfidenceWeightsDownOutliers) {
  testing::SphereScene s;
  ReconInput in = testing::make_sphere_input(s);
  // A third of the frames have depth 6 mm too far (within the truncation band) and confidence 1,
  // the others confidence 100: the weighting should remove most of the bias.
  for (auto& f : in.frames) {
    const bool bad = f.id % 3 == 0;
    f.confidence.assign(f.depth.size(), bad ? 1.0f : 100.0f);
    if (bad)
      for (auto& d : f.depth)
        if (d > 0) d += 0.006f;
  }
  TsdfOptions opt;
  opt.resolution = 64;
  opt.truncation_voxels = 8;
  const auto gt = testing::sphere_mesh(s);
  const double with_conf = score(tsdf_fusion(in, opt), gt).accuracy_cm;
  opt.use_confidence = false;
  const double without = score(tsdf_fusion(in, opt), gt).accuracy_cm;
  EXPECT_LT(with_conf, 0.7 * without) << with_conf << " vs " << without;
}

TEST(ReconInput, ReadsFolderAndNamesMissingFiles) {
  testing::SphereScene s;
  s.frames = 3;
  s.width = 32;
  s.height = 24;
  s.focal = 30;
  const ReconInput in = testing::make_sphere_input(s);
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("recon_input_test_{}", ::getpid());
  std::filesystem::remove_all(dir);
  testing::write_input_folder(in, dir);
  {
    const ReconInput back = read_recon_input(dir);
    ASSERT_EQ(back.frames.size(), 3u);
    EXPECT_TRUE(back.has_masks());
    EXPECT_TRUE(back.has_depth());
    EXPECT_EQ(back.frames[1].mask, in.frames[1].mask);
    EXPECT_EQ(back.frames[1].depth, in.frames[1].depth);
    EXPECT_TRUE(back.frames[2].world_from_cam.matrix().isApprox(in.frames[2].world_from_cam.matrix(), 1e-9));
  }
  // Per-frame intrinsics override the shared ones.
  core::write_file_atomic(dir / "intrinsics.json",
                          std::string(R"({"width": 32, "height": 24, "fx": 30, "fy": 30, "cx": 15.5, "cy": 11.5,
                                         "frames": {"0000000001": {"fx": 33, "fy": 34, "cx": 15, "cy": 11}}})"));
  {
    const ReconInput back = read_recon_input(dir);
    EXPECT_EQ(back.frames[0].camera.fx, 30);
    EXPECT_EQ(back.frames[1].camera.fx, 33);
    EXPECT_EQ(back.frames[1].camera.fy, 34);
  }
  auto expect_error = [&](const std::string& needle) {
    try {
      read_recon_input(dir);
      ADD_FAILURE() << "no error, expected one naming " << needle;
    } catch (const core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  std::filesystem::remove(dir / "mask" / "0000000002.png");
  expect_error("0000000002.png");
  std::filesystem::remove_all(dir / "mask");
  EXPECT_FALSE(read_recon_input(dir).has_masks());
  std::filesystem::remove(dir / "depth" / "0000000001.exr");
  expect_error("0000000001.exr");
  core::write_file_atomic(dir / "intrinsics.json", std::string(R"({"width": 32, "height": 24, "fx": 30})"));
  expect_error("'fy'");
  std::filesystem::remove(dir / "poses.json");
  expect_error("poses.json");
  std::filesystem::remove_all(dir);
}

TEST(MeshExport, GlbPlyObjRoundTrip) {
  core::TriangleMesh m = marching_cubes(sphere_grid(0.05, 10));
  m.colors.assign(m.vertices.size(), Eigen::Vector3f(1.0f, 0.5f, 0.0f));
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("recon_export_test_{}", ::getpid());
  write_recon_meshes(dir, m);
  for (const char* ext : {"ply", "obj", "glb"}) {
    const core::TriangleMesh back = core::load_mesh(dir / (std::string("mesh.") + ext));
    EXPECT_EQ(back.faces.size(), m.faces.size()) << ext;
    ASSERT_EQ(back.colors.size(), back.vertices.size()) << ext;
    const auto b0 = core::bounds(m), b1 = core::bounds(back);
    EXPECT_TRUE(b0.min.isApprox(b1.min, 1e-5f) && b0.max.isApprox(b1.max, 1e-5f)) << ext;
    // PLY/OBJ keep the (sRGB) values; glTF stores linear colour.
    const float g = std::string(ext) == "glb" ? 0.2140f : 0.5f;
    EXPECT_NEAR(back.colors[0].y(), g, 3e-3f) << ext;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace host3r::recon
