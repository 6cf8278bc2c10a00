#include "datagen/open_hand.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include "core/io/io_test_util.h"
#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::datagen {
namespace {

namespace fs = std::filesystem;

fs::path makehuman_dir() {
  const char* shared = std::getenv("HOST3R_SHARED_DIR");
  return fs::path(shared != nullptr ? shared : "../shared") / "assets" / "makehuman";
}

const DerivedOpenHand& derived() {
  static const DerivedOpenHand hand = derive_open_hand(makehuman_dir());
  return hand;
}

#define REQUIRE_MAKEHUMAN()                                                               \
  if (!fs::exists(makehuman_dir() / "base.obj")) GTEST_SKIP() << "no MakeHuman assets at " \
                                                              << makehuman_dir()

TEST(OpenHand, ShippedAssetEqualsFreshDerivation) {
  REQUIRE_MAKEHUMAN();
  const std::string shipped = core::read_file_text(default_open_hand_path());
  EXPECT_TRUE(shipped == open_hand_asset_text(derived()))
      << "assets/hand/open_hand_right.txt is stale: regenerate it with "
         "'host3r datagen make-hand' (see assets/hand/README.md)";
}

TEST(OpenHand, CutMatchesBaseMeshUpToRigidMotionAndDecimetres) {
  REQUIRE_MAKEHUMAN();
  std::vector<Eigen::Vector3d> obj;
  std::istringstream in(core::read_file_text(makehuman_dir() / "base.obj"));
  std::string line;
  while (std::getline(in, line)) {
    if (!line.starts_with("v ")) continue;
    std::istringstream ls(line.substr(2));
    Eigen::Vector3d v;
    ls >> v.x() >> v.y() >> v.z();
    obj.push_back(v);
  }
  const auto& h = derived();
  ASSERT_EQ(h.source_vertices.size(), h.data.vertices.size());
  const size_t n = h.data.vertices.size();
  EXPECT_GT(n, 1500u);
  EXPECT_LT(n, 2600u);
  for (size_t i = 0; i < n; i += 7) {
    const size_t j = (i * 31 + 11) % n;
    const double d_hand = (h.data.vertices[i] - h.data.vertices[j]).norm();
    const double d_obj = (obj[h.source_vertices[i]] - obj[h.source_vertices[j]]).norm();
    EXPECT_NEAR(d_hand, 0.1 * d_obj, 2e-7) << i << " " << j;
  }
}

TEST(OpenHand, CanonicalFrameAndSize) {
  REQUIRE_MAKEHUMAN();
  const auto& d = derived().data;
  EXPECT_LT(d.joints[0].norm(), 1e-7);
  const Eigen::Vector3d middle = d.joints[finger_joint(1, 0)].normalized();
  EXPECT_NEAR(middle.x(), -1.0, 1e-6);
  const Eigen::Vector3d thumb_side = d.joints[finger_joint(0, 0)] - d.joints[finger_joint(2, 0)];
  EXPECT_GT(thumb_side.z(), 0.0);
  EXPECT_NEAR(thumb_side.y(), 0.0, 1e-6);
  // Hand length (wrist to the middle fingertip) of an adult: 16-21 cm.
  const double length = d.vertices[d.tip_vertices[2]].norm();
  EXPECT_GT(length, 0.16);
  EXPECT_LT(length, 0.21);
  // The rest fingers curl slightly toward the palm, which faces -y.
  for (int t = 1; t < kNumFingers; ++t) {
    const int f = kTipFingerOrder[t];
    EXPECT_LT(d.vertices[d.tip_vertices[t]].y(), d.joints[finger_joint(f, 0)].y()) << kFingerNames[f];
  }
}

TEST(OpenHand, WeightsRenormalisedAndFacesValid) {
  REQUIRE_MAKEHUMAN();
  const auto& d = derived().data;
  for (Eigen::Index i = 0; i < d.weights.rows(); ++i) ASSERT_NEAR(d.weights.row(i).sum(), 1.0, 1e-4);
  EXPECT_GT(d.faces.size(), 2500u);
  std::vector<int> used(d.vertices.size(), 0);
  for (const auto& f : d.faces) for (int c = 0; c < 3; ++c) used[f[c]] = 1;
  for (int u : used) EXPECT_EQ(u, 1);
}

TEST(OpenHand, AssetRoundTripsAndRejectsCorruptFiles) {
  REQUIRE_MAKEHUMAN();
  const fs::path dir = fs::temp_directory_path() / fmt::format("host3r_open_hand_{}", ::getpid());
  const fs::path path = dir / "hand.txt";
  write_open_hand_asset(path, derived());
  const HandModelData back = read_open_hand_asset(path);
  const auto& d = derived().data;
  ASSERT_EQ(back.vertices.size(), d.vertices.size());
  for (size_t i = 0; i < d.vertices.size(); ++i) EXPECT_EQ(back.vertices[i], d.vertices[i]);
  ASSERT_EQ(back.weights.size(), d.weights.size());
  for (Eigen::Index i = 0; i < d.weights.size(); ++i) ASSERT_EQ(back.weights.data()[i], d.weights.data()[i]);
  EXPECT_EQ(back.tip_vertices, d.tip_vertices);

  std::string text = open_hand_asset_text(derived());
  const std::string bad = text.substr(0, text.find("faces")) + "faces 1\n0 1 99999999\n";
  core::write_file_atomic(path, bad);
  try {
    read_open_hand_asset(path);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hand.txt:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("99999999"), std::string::npos) << e.what();
  }
  core::write_file_atomic(path, std::string("host3r_hand 2\n"));
  EXPECT_THROW(read_open_hand_asset(path), core::InputError);
  fs::remove_all(dir);
}

TEST(OpenHand, CountsTheFileCannotHoldAreRefusedBeforeAllocation) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("host3r_open_hand_counts_{}", ::getpid());
  const fs::path path = dir / "hand.txt";
  core::write_file_atomic(path, std::string("host3r_hand 1\nname h\nvertices 1000000000000\n0 0 0\n"));
  EXPECT_TRUE(core::testing::throws_input_error(
      [&] { read_open_hand_asset(path); },
      {"hand.txt:3:", "a vertices count the rest of the file can hold", "1000000000000"}));
  core::write_file_atomic(path, std::string("host3r_hand 1\nname h\nvertices 1\n0 0 0\nfaces 99999999\n0 0 0\n"));
  EXPECT_THROW(read_open_hand_asset(path), core::InputError);
  fs::remove_all(dir);
}

TEST(OpenHand, MissingMakeHumanFilesNameThePath) {
  try {
    derive_open_hand("/nonexistent/makehuman");
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/makehuman"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace host3r::datagen
