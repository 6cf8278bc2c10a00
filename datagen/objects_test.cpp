#include "datagen/objects.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "datagen/mesh_checks.h"

namespace host3r::datagen {
namespace {

TEST(Objects, EveryCategoryIsClosedOrientedAndSized) {
  for (int c = 0; c < kNumObjectCategories; ++c) {
    const auto category = static_cast<ObjectCategory>(c);
    for (uint64_t seed = 0; seed < 6; ++seed) {
      core::Rng rng(seed, c);
      const core::TriangleMesh mesh = make_object(category, rng);
      SCOPED_TRACE(fmt::format("{} seed {}", category_name(category), seed));
      ASSERT_NO_THROW(core::validate_mesh(mesh, mesh.name));
      const ClosedMeshReport r = analyze_closed_mesh(mesh);
      EXPECT_TRUE(r.closed()) << "boundary " << r.boundary_edges << " nonmanifold " << r.nonmanifold_edges
                              << " misoriented " << r.misoriented_edges << " degenerate " << r.degenerate_faces;
      EXPECT_GT(r.volume, 0.0);
      const core::Aabb3f box = core::bounds(mesh);
      const float size = box.extent().maxCoeff();
      EXPECT_GE(size, 0.03f - 1e-4f);
      EXPECT_LE(size, 0.25f + 1e-4f);
      EXPECT_LT(box.center().norm(), 1e-5f);
      ASSERT_EQ(mesh.uvs.size(), mesh.vertices.size());
      ASSERT_EQ(mesh.normals.size(), mesh.vertices.size());
      for (const auto& uv : mesh.uvs) {
        ASSERT_GE(uv.minCoeff(), 0.0f);
        ASSERT_LE(uv.maxCoeff(), 1.0f);
      }
      EXPECT_FALSE(mesh.texture.empty());
      EXPECT_EQ(mesh.name, fmt::format("procedural/{}", category_name(category)));
    }
  }
}

TEST(Objects, SizeOptionsAreHonoured) {
  ObjectOptions small;
  small.max_size = 0.06;
  for (int c = 0; c < kNumObjectCategories; ++c) {
    core::Rng rng(5, c);
    const core::TriangleMesh mesh = make_object(static_cast<ObjectCategory>(c), rng, small);
    EXPECT_LE(core::bounds(mesh).extent().maxCoeff(), 0.06f + 1e-4f) << category_name(static_cast<ObjectCategory>(c));
  }
}

TEST(Objects, DeterministicPerSeedAndVariedAcrossSeeds) {
  core::Rng a(42), b(42), c(43);
  const auto ma = make_object(ObjectCategory::kMug, a), mb = make_object(ObjectCategory::kMug, b),
             mc = make_object(ObjectCategory::kMug, c);
  ASSERT_EQ(ma.vertices.size(), mb.vertices.size());
  for (size_t i = 0; i < ma.vertices.size(); ++i) ASSERT_EQ(ma.vertices[i], mb.vertices[i]);
  EXPECT_EQ(ma.texture.rgb, mb.texture.rgb);
  EXPECT_NE(core::bounds(ma).extent(), core::bounds(mc).extent());
  EXPECT_NE(ma.texture.rgb, mc.texture.rgb);
}

TEST(Objects, CategoryNamesParse) {
  for (int c = 0; c < kNumObjectCategories; ++c)
    EXPECT_EQ(parse_category(kObjectCategoryNames[c]), static_cast<ObjectCategory>(c));
  try {
    parse_category("teapot");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'teapot'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("bottle, mug"), std::string::npos);
  }
}

TEST(Objects, TexturesDifferByStyle) {
  core::Rng rng(1);
  const auto solid = make_texture(TextureStyle::kSolid, rng, 64);
  const auto checker = make_texture(TextureStyle::kChecker, rng, 64);
  ASSERT_EQ(solid.rgb.size(), 64u * 64u * 3u);
  auto variance = [](const core::TextureImage& t) {
    double m = 0, m2 = 0;
    for (uint8_t v : t.rgb) m += v, m2 += double(v) * v;
    m /= t.rgb.size();
    return m2 / t.rgb.size() - m * m;
  };
  EXPECT_GT(variance(checker), variance(solid));
}

// Share of horizontally adjacent texel pairs whose colours differ by more than 48 in a channel.
double edge_share(const core::TextureImage& t) {
  size_t edges = 0;
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x + 1 < t.width; ++x) {
      const size_t a = (size_t(y) * t.width + x) * 3;
      for (int k = 0; k < 3; ++k)
        if (std::abs(int(t.rgb[a + k]) - int(t.rgb[a + 3 + k])) > 48) {
          ++edges;
          break;
        }
    }
  return double(edges) / (double(t.height) * (t.width - 1));
}

TEST(Objects, ProductTextureIsDeterministicBusyAndDifferentOnEverySide) {
  core::Rng a(7), b(7), c(7);
  const auto t = make_texture(TextureStyle::kProduct, a, 512);
  EXPECT_EQ(make_texture(TextureStyle::kProduct, b, 512).rgb, t.rgb);
  const auto label = make_texture(TextureStyle::kLabel, c, 512);
  // Printed matter everywhere: far more edges than the plain label style.
  EXPECT_GT(edge_share(t), 0.03);
  EXPECT_GT(edge_share(t), 3 * edge_share(label));
  // The four quarters around the u seam (the sides of a can) are not copies of one another.
  const int q = t.width / 4;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      double diff = 0;
      for (int y = 0; y < t.height; ++y)
        for (int x = 0; x < q; ++x)
          for (int k = 0; k < 3; ++k)
            diff += std::abs(int(t.rgb[(size_t(y) * t.width + i * q + x) * 3 + k]) -
                             int(t.rgb[(size_t(y) * t.width + j * q + x) * 3 + k]));
      EXPECT_GT(diff / (double(t.height) * q * 3), 4.0) << "quarters " << i << " and " << j;
    }
  EXPECT_EQ(parse_texture_style("product"), TextureStyle::kProduct);
  EXPECT_THROW(parse_texture_style("plaid"), core::InputError);
}

TEST(Objects, TextureStyleOverrideKeepsTheGeometry) {
  for (int c = 0; c < kNumObjectCategories; ++c) {
    core::Rng r1(11, c), r2(11, c);
    ObjectOptions product;
    product.texture_style = TextureStyle::kProduct;
    product.texture_size = 128;
    ObjectOptions plain;
    plain.texture_size = 128;
    const auto m1 = make_object(ObjectCategory(c), r1, plain);
    const auto m2 = make_object(ObjectCategory(c), r2, product);
    ASSERT_EQ(m1.vertices.size(), m2.vertices.size()) << category_name(ObjectCategory(c));
    for (size_t i = 0; i < m1.vertices.size(); ++i) ASSERT_EQ(m1.vertices[i], m2.vertices[i]);
    EXPECT_EQ(m1.uvs, m2.uvs);
    EXPECT_NE(m1.texture.rgb, m2.texture.rgb);
    EXPECT_EQ(m2.texture.width, 128);
  }
}

core::TriangleMesh tetrahedron() {
  core::TriangleMesh m;
  m.name = "tet.obj";
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

TEST(MeshChecks, TetrahedronIsClosedWithKnownVolume) {
  const ClosedMeshReport r = analyze_closed_mesh(tetrahedron());
  EXPECT_TRUE(r.closed());
  EXPECT_NEAR(r.volume, 1.0 / 6.0, 1e-12);
  auto flipped = tetrahedron();
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  EXPECT_EQ(analyze_closed_mesh(flipped).misoriented_edges, 3u);
  auto open = tetrahedron();
  open.faces.pop_back();
  EXPECT_EQ(analyze_closed_mesh(open).boundary_edges, 3u);
}

void expect_input_error(const core::TriangleMesh& m, const std::string& fragment) {
  try {
    core::TriangleMesh copy = m;
    normalize_to_diagonal(copy, 0.1);
    FAIL() << "expected InputError containing " << fragment;
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tet.obj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(MeshChecks, DegenerateUserMeshesAreInputErrors) {
  auto m = tetrahedron();
  m.faces.clear();
  expect_input_error(m, "no triangles");
  m = tetrahedron();
  m.vertices[2].y() = std::nanf("");
  expect_input_error(m, "not finite");
  m = tetrahedron();
  for (auto& v : m.vertices) v = Eigen::Vector3f(1, 2, 3);
  expect_input_error(m, "zero extent");
  m = tetrahedron();
  m.faces[1][2] = 9;
  expect_input_error(m, "outside [0, 4)");
  m = tetrahedron();
  m.uvs.resize(2);
  expect_input_error(m, "uvs");
}

TEST(MeshChecks, NormalizeCentresAndScalesToDiagonal) {
  auto m = tetrahedron();
  for (auto& v : m.vertices) v = v * 3.0f + Eigen::Vector3f(5, -2, 1);
  normalize_to_diagonal(m, 0.2);
  const core::Aabb3f box = core::bounds(m);
  EXPECT_NEAR(box.extent().norm(), 0.2, 1e-6);
  EXPECT_LT(box.center().norm(), 1e-6);
}

}  // namespace
}  // namespace host3r::datagen
