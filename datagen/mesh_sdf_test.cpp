#include "datagen/mesh_sdf.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "datagen/mesh_checks.h"
#include "datagen/objects.h"

namespace host3r::datagen {
namespace {

using Eigen::Vector3d;

// Closest point by plane projection, else the best of the three edges (not Ericson's method).
Vector3d closest_reference(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d n = (b - a).cross(c - a).normalized();
  const Vector3d q = p - n * n.dot(p - a);
  const double area = (b - a).cross(c - a).dot(n);
  const double u = (c - b).cross(q - b).dot(n) / area, v = (a - c).cross(q - c).dot(n) / area;
  if (u >= 0 && v >= 0 && u + v <= 1) return q;
  Vector3d best = a;
  for (const auto& [s, e] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
    const double t = std::clamp((p - s).dot(e - s) / (e - s).squaredNorm(), 0.0, 1.0);
    const Vector3d x = s + t * (e - s);
    if ((p - x).norm() < (p - best).norm()) best = x;
  }
  return best;
}

// Generalised winding number (sum of signed solid angles / 4 pi).
double winding(const Vector3d& p, const WeldedMesh& m) {
  double sum = 0;
  for (const auto& f : m.faces) {
    const Vector3d a = m.vertices[f[0]].cast<double>() - p, b = m.vertices[f[1]].cast<double>() - p,
                   c = m.vertices[f[2]].cast<double>() - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    sum += 2.0 * std::atan2(num, den);
  }
  return sum / (4.0 * std::numbers::pi);
}

TEST(MeshSdf, MatchesBruteForceDistanceAndWindingSign) {
  for (const auto category : {ObjectCategory::kMug, ObjectCategory::kKnife, ObjectCategory::kBall,
                              ObjectCategory::kBowl, ObjectCategory::kBottle}) {
    core::Rng rng(9, static_cast<uint64_t>(category));
    ObjectOptions opts;
    opts.radial_segments = 24;
    opts.grid = 8;
    opts.texture_size = 8;
    const core::TriangleMesh mesh = make_object(category, rng, opts);
    const MeshSdf sdf(mesh);
    const WeldedMesh w = weld_by_position(mesh);
    const core::Aabb3f box = core::bounds(mesh);
    int checked = 0;
    for (int i = 0; i < 120; ++i) {
      Vector3d p;
      // Half near the surface, half up to 10 cm away (far points reach vertex and edge features).
      const double margin = i % 2 == 0 ? 0.02 : 0.1;
      for (int c = 0; c < 3; ++c) p[c] = rng.uniform(box.min[c] - margin, box.max[c] + margin);
      double best = 1e9;
      for (const auto& f : w.faces)
        best = std::min(best, (p - closest_reference(p, w.vertices[f[0]].cast<double>(), w.vertices[f[1]].cast<double>(),
                                                     w.vertices[f[2]].cast<double>()))
                                  .norm());
      const MeshSdf::Result r = sdf.query(p);
      ASSERT_TRUE(r.found());
      EXPECT_NEAR(std::abs(r.distance), best, 1e-7) << category_name(category) << " point " << i;
      EXPECT_NEAR((r.point - p).norm(), best, 1e-7);
      if (best < 1e-4) continue;  // sign is ill-posed on the surface
      const bool inside = winding(p, w) > 0.5;
      // Mug and knife are unions of overlapping parts: inside the union the closest surface
      // can be a sunken part's (documented in mesh_sdf.h); outside, the sign is exact.
      const bool union_of_parts = category == ObjectCategory::kMug || category == ObjectCategory::kKnife;
      if (inside && union_of_parts) continue;
      EXPECT_EQ(r.distance < 0, inside) << category_name(category) << " point " << i << " d " << r.distance;
      ++checked;
    }
    EXPECT_GT(checked, 60);
  }
}

TEST(MeshSdf, BoundedQueryReportsNothingFar) {
  core::Rng rng(1);
  const MeshSdf sdf(make_object(ObjectCategory::kBall, rng));
  const MeshSdf::Result far = sdf.query(Vector3d(1, 0, 0), 0.05);
  EXPECT_FALSE(far.found());
  EXPECT_EQ(far.distance, 0.05);
  const MeshSdf::Result near = sdf.query(Vector3d(1, 0, 0));
  EXPECT_TRUE(near.found());
  EXPECT_GT(near.distance, 0.9);
  EXPECT_GT(near.normal.x(), 0.99);
  EXPECT_LT(sdf.signed_distance(Vector3d::Zero()), -0.015);
}

TEST(MeshSdf, ObjectNormalsPointOutward) {
  for (int c = 0; c < kNumObjectCategories; ++c) {
    core::Rng rng(2, c);
    const core::TriangleMesh mesh = make_object(static_cast<ObjectCategory>(c), rng);
    const MeshSdf sdf(mesh);
    int outside = 0, inside = 0, total = 0;
    for (size_t i = 0; i < mesh.faces.size(); i += 3) {
      const auto& f = mesh.faces[i];
      const Vector3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(),
                     cc = mesh.vertices[f[2]].cast<double>();
      const Vector3d n = (b - a).cross(cc - a);
      if (n.norm() < 1e-10) continue;
      const Vector3d centroid = (a + b + cc) / 3.0, un = n.normalized();
      ++total;
      outside += sdf.signed_distance(centroid + 5e-4 * un) > 0;
      inside += sdf.signed_distance(centroid - 5e-4 * un) < 0;
    }
    EXPECT_GT(outside, 0.95 * total) << kObjectCategoryNames[c];
    EXPECT_GT(inside, 0.95 * total) << kObjectCategoryNames[c];
  }
}

}  // namespace
}  // namespace host3r::datagen
