#include "datagen/grasp.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "datagen/objects.h"
#include "datagen/open_hand.h"

namespace host3r::datagen {
namespace {

const HandModel& hand() {
  static const HandModel model = load_open_hand(default_open_hand_path());
  return model;
}

TEST(Grasp, SameSeedGivesIdenticalGrasp) {
  core::Rng rng(7);
  const MeshSdf sdf(make_object(ObjectCategory::kBottle, rng));
  const Grasp a = synthesize_grasp(hand(), sdf, 123, 4);
  const Grasp b = synthesize_grasp(hand(), sdf, 123, 4);
  const Grasp c = synthesize_grasp(hand(), sdf, 123, 5);
  EXPECT_EQ(a.pose, b.pose);
  EXPECT_EQ(a.object_from_hand, b.object_from_hand);
  EXPECT_EQ(a.score, b.score);
  EXPECT_EQ(a.attempts, b.attempts);
  EXPECT_NE(a.object_from_hand, c.object_from_hand);
}

// Regression: a second call (same MeshSdf, or a MeshSdf built again from the same mesh) must
// return exactly the same grasp; the Multi-View ObMan shards depend on it.
TEST(Grasp, RepeatedCallsAndRebuiltSdfGiveIdenticalGrasps) {
  GraspOptions options;
  options.max_attempts = 4;
  for (int c = 0; c < kNumObjectCategories; ++c) {
    core::Rng rng(11, static_cast<uint64_t>(c));
    const core::TriangleMesh mesh = make_object(ObjectCategory(c), rng);
    const MeshSdf sdf(mesh);
    const MeshSdf rebuilt(mesh);
    for (uint64_t index = 0; index < 3; ++index) {
      const Grasp a = synthesize_grasp(hand(), sdf, 99, index, options);
      const Grasp b = synthesize_grasp(hand(), sdf, 99, index, options);
      const Grasp r = synthesize_grasp(hand(), rebuilt, 99, index, options);
      for (const Grasp* other : {&b, &r}) {
        EXPECT_EQ(a.pose, other->pose) << category_name(ObjectCategory(c)) << " index " << index << (other == &b ? " second call" : " rebuilt sdf");
        EXPECT_EQ(a.object_from_hand, other->object_from_hand) << category_name(ObjectCategory(c));
        EXPECT_EQ(a.score, other->score) << category_name(ObjectCategory(c));
        EXPECT_EQ(a.attempts, other->attempts) << category_name(ObjectCategory(c));
      }
    }
  }
}

TEST(Grasp, ReportedMetricsMatchAnIndependentCheck) {
  core::Rng rng(3);
  const core::TriangleMesh mesh = make_object(ObjectCategory::kMug, rng);
  const MeshSdf sdf(mesh);
  const GraspOptions options;
  const Grasp g = synthesize_grasp(hand(), sdf, 5, 0, options);
  ASSERT_TRUE(g.valid);
  EXPECT_TRUE(hand().within_limits(g.pose, 1e-9));
  EXPECT_EQ(g.pose.head<3>(), Eigen::Vector3d::Zero());
  const Eigen::Matrix3d r = g.object_from_hand.topLeftCorner<3, 3>();
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  const auto verts = grasp_vertices(hand(), g);
  double deepest = 0;
  std::array<bool, kNumFingers> touch{};
  for (size_t v = 0; v < verts.size(); ++v) {
    const double d = sdf.signed_distance(verts[v]);
    deepest = std::max(deepest, -d);
    const int k = hand().dominant_joint()[v];
    if (k > 0 && d < options.contact_distance) touch[(k - 1) / 3] = true;
  }
  EXPECT_NEAR(deepest, g.max_penetration, 1e-12);
  EXPECT_LE(deepest, options.max_penetration);
  EXPECT_EQ(touch, g.finger_contact);
  EXPECT_GE(g.fingers_in_contact, 3);
  EXPECT_GE(g.normal_spread, 0.0);
  EXPECT_LE(g.normal_spread, 1.0);
}

// Acceptance: on the procedural set, >= 80% of sampled grasps have max penetration <= 2 mm
// and >= 3 fingers in contact.
TEST(Grasp, ProceduralSetSuccessRate) {
  int valid = 0, total = 0;
  for (int c = 0; c < kNumObjectCategories; ++c) {
    for (uint64_t i = 0; i < 2; ++i) {
      core::Rng rng(100 + i, c);
      const MeshSdf sdf(make_object(static_cast<ObjectCategory>(c), rng));
      const Grasp g = synthesize_grasp(hand(), sdf, 1, c * 10 + i);
      ++total;
      const bool ok = g.max_penetration <= 0.002 && g.fingers_in_contact >= 3;
      EXPECT_EQ(ok, g.valid);
      valid += ok;
      if (!ok) std::printf("no valid grasp on %s %d after %d attempts\n", kObjectCategoryNames[c].data(), int(i), g.attempts);
    }
  }
  EXPECT_GE(valid, 0.8 * total);
}

}  // namespace
}  // namespace host3r::datagen
