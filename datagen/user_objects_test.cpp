#include "datagen/user_objects.h"

#include <gtest/gtest.h>

#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "datagen/objects.h"

namespace host3r::datagen {
namespace {

namespace fs = std::filesystem;

class UserObjects : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / fmt::format("host3r_user_objects_{}", ::getpid());
    fs::remove_all(root_);
    core::Rng rng(1);
    core::TriangleMesh box = make_object(ObjectCategory::kBox, rng);
    // ShapeNet-style: synset/instance/models/model_normalized.obj (+ a sibling that is ignored).
    core::save_mesh(root_ / "02876657" / "abc" / "models" / "model_normalized.obj", box);
    core::save_mesh(root_ / "02876657" / "abc" / "models" / "other.ply", box);
    core::save_mesh(root_ / "ycb" / "can.ply", make_object(ObjectCategory::kCan, rng));
    core::write_file_atomic(root_ / "broken" / "garbage.obj", std::string("this is not a mesh\n"));
    core::write_file_atomic(root_ / "broken" / "flat.obj", std::string("v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n"));
    core::write_file_atomic(root_ / "broken" / "textured.obj",
                            std::string("mtllib textured.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                        "usemtl m\nf 1/1 2/2 3/3\n"));
    core::write_file_atomic(root_ / "broken" / "textured.mtl", std::string("newmtl m\nmap_Kd missing_texture.png\n"));
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

TEST_F(UserObjects, FindsShapeNetAndPlainFiles) {
  const auto files = find_mesh_files(root_);
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.filename().string());
  EXPECT_EQ(names, (std::vector<std::string>{"model_normalized.obj", "flat.obj", "garbage.obj", "textured.obj",
                                             "can.ply"}));
}

TEST_F(UserObjects, UnreadFormatsAreNamedNotPassedOverSilently) {
  const fs::path extra = root_ / "extra";
  fs::create_directories(extra);
  for (const char* f : {"chair.blend", "cup.M3D", "README", "label.png", "cup.mtl", "notes.txt"})
    core::write_file_atomic(extra / f, std::string("x"));
  std::vector<std::string> skipped;
  const auto files = find_mesh_files(root_, &skipped);
  for (const auto& f : files) EXPECT_NE(f.parent_path(), extra) << f;
  ASSERT_EQ(skipped.size(), 3u);  // sorted by path; textures, materials and text pass silently
  EXPECT_NE(skipped[0].find((extra / "README").string() + ": '(no extension)' is not one of the mesh formats read"),
            std::string::npos) << skipped[0];
  EXPECT_NE(skipped[1].find((extra / "chair.blend").string() + ": '.blend' is not one of the mesh formats read (.obj"),
            std::string::npos) << skipped[1];
  EXPECT_NE(skipped[2].find("cup.M3D: '.m3d'"), std::string::npos) << skipped[2];
  fs::remove_all(extra);
}

TEST_F(UserObjects, DegenerateFilesAreSkippedByName) {
  const UserObjectScan scan = load_user_objects(root_, 3);
  ASSERT_EQ(scan.objects.size(), 2u);
  ASSERT_EQ(scan.skipped.size(), 3u);
  for (const auto& s : scan.skipped) EXPECT_NE(s.find(root_.string()), std::string::npos) << s;
  EXPECT_NE(scan.skipped[0].find("flat.obj"), std::string::npos);
  EXPECT_NE(scan.skipped[2].find("missing_texture.png"), std::string::npos) << scan.skipped[2];
  for (const auto& m : scan.objects) {
    const core::Aabb3f b = core::bounds(m);
    EXPECT_LT(b.center().norm(), 1e-5f);
    EXPECT_GE(b.extent().norm(), 0.1f - 1e-5f);
    EXPECT_LE(b.extent().norm(), 0.3f + 1e-5f);
  }
  // Deterministic per (seed, index).
  const UserObjectScan again = load_user_objects(root_, 3);
  EXPECT_EQ(core::bounds(again.objects[0]).extent(), core::bounds(scan.objects[0]).extent());
}

TEST_F(UserObjects, RequiredTextureAndMissingRoot) {
  core::TriangleMesh tet;
  tet.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tet.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const fs::path path = root_ / "plain" / "tet.ply";
  core::save_mesh(path, tet);
  core::Rng rng(0);
  EXPECT_TRUE(load_user_object(path, rng).has_value());
  UserObjectOptions options;
  options.require_texture = true;
  EXPECT_FALSE(load_user_object(path, rng, options).has_value());
  EXPECT_THROW(load_user_objects(root_ / "nope", 1), core::InputError);
}

}  // namespace
}  // namespace host3r::datagen
