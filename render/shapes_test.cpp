#include "render/shapes.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace host3r::render {
namespace {

// Every face's geometric normal points away from the shape's centre (outward, CCW winding).
void expect_outward(const core::TriangleMesh& m) {
  for (const auto& f : m.faces) {
    const Eigen::Vector3f a = m.vertices[size_t(f[0])], b = m.vertices[size_t(f[1])], c = m.vertices[size_t(f[2])];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    ASSERT_GT(n.dot((a + b + c) / 3.0f), 0.0f) << m.name;
  }
}

TEST(Shapes, IcosphereCountsRadiusWinding) {
  const auto m = make_icosphere(0.3f, 3);
  EXPECT_EQ(m.num_faces(), 20u * 64u);
  EXPECT_EQ(m.num_vertices(), 10u * 64u + 2u);
  for (size_t i = 0; i < m.num_vertices(); ++i) {
    EXPECT_NEAR(m.vertices[i].norm(), 0.3f, 1e-6f);
    EXPECT_NEAR(m.normals[i].dot(m.vertices[i].normalized()), 1.0f, 1e-6f);
  }
  expect_outward(m);
}

TEST(Shapes, BoxIsClosedAndOutward) {
  const auto m = make_box({0.1f, 0.2f, 0.3f});
  EXPECT_EQ(m.num_faces(), 12u);
  expect_outward(m);
  const auto box = core::bounds(m);
  EXPECT_TRUE(box.max.isApprox(Eigen::Vector3f(0.1f, 0.2f, 0.3f)));
}

TEST(Shapes, CapsuleOutwardAndBounded) {
  const auto m = make_capsule(0.01f, 0.05f, 16, 6);
  expect_outward(m);
  const auto box = core::bounds(m);
  EXPECT_NEAR(box.max.z(), 0.035f, 1e-6f);
  EXPECT_NEAR(box.min.z(), -0.035f, 1e-6f);
}

TEST(Shapes, PlaneNormalAndUvs) {
  const auto m = make_plane(1.0f, 0.5f, 4);
  EXPECT_EQ(m.num_faces(), 32u);
  for (const auto& f : m.faces) {
    const Eigen::Vector3f n = (m.vertices[size_t(f[1])] - m.vertices[size_t(f[0])]).cross(m.vertices[size_t(f[2])] - m.vertices[size_t(f[0])]);
    EXPECT_GT(n.z(), 0.0f);
  }
  EXPECT_TRUE(m.uvs.front().isApprox(Eigen::Vector2f(0, 0)));
  EXPECT_TRUE(m.uvs.back().isApprox(Eigen::Vector2f(1, 1)));
}

TEST(Shapes, CheckerTexture) {
  const auto t = make_checker_texture(8, 2, {255, 0, 0}, {0, 0, 255});
  EXPECT_EQ(t.rgb[0], 255);
  EXPECT_EQ(t.rgb[(0 * 8 + 4) * 3 + 2], 255);
  EXPECT_EQ(t.rgb[(4 * 8 + 4) * 3 + 0], 255);
}

}  // namespace
}  // namespace host3r::render
