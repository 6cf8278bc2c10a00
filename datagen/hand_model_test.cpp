#include "datagen/hand_model.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/util/rng.h"
#include "datagen/open_hand.h"

namespace host3r::datagen {
namespace {

const HandModel& hand() {
  static const HandModel model = load_open_hand(default_open_hand_path());
  return model;
}

// Joints in the subtree of k (k and its descendants).
std::vector<char> subtree(const HandModel& m, int k) {
  std::vector<char> in(kNumHandJoints, 0);
  in[k] = 1;
  for (int j = 1; j < kNumHandJoints; ++j)
    if (in[m.parents()[j]]) in[j] = 1;
  return in;
}

TEST(HandModel, RestPoseReproducesTheCutMesh) {
  const HandOutput out = hand().forward(HandPose::Zero());
  ASSERT_EQ(out.vertices.size(), hand().num_vertices());
  for (size_t i = 0; i < out.vertices.size(); ++i)
    ASSERT_LT((out.vertices[i] - hand().rest_vertices()[i]).norm(), 1e-12) << i;
  const auto rest = hand().rest_joints();
  for (int k = 0; k < kNumHandJoints; ++k) EXPECT_LT((out.joints[k] - rest[k]).norm(), 1e-12);
}

TEST(HandModel, RotatingOneJointMovesOnlyItsSubtree) {
  const HandModel& m = hand();
  const HandOutput rest = m.forward(HandPose::Zero());
  for (int k = 1; k < kNumHandJoints; ++k) {
    HandPose pose = HandPose::Zero();
    pose.segment<3>(3 * k) = Eigen::Vector3d(0.3, -0.5, 0.4);
    const HandOutput out = m.forward(pose);
    const auto in = subtree(m, k);
    int moved = 0;
    for (size_t v = 0; v < m.num_vertices(); ++v) {
      double w_sub = 0.0;
      for (int j = 0; j < kNumHandJoints; ++j)
        if (in[j]) w_sub += m.weights()(v, j);
      const double d = (out.vertices[v] - rest.vertices[v]).norm();
      if (w_sub == 0.0) {
        ASSERT_LT(d, 1e-12) << "joint " << k << " moved vertex " << v;
      }
      if (w_sub > 0.5 && d > 1e-4) ++moved;
    }
    EXPECT_GT(moved, 10) << "joint " << k;
    for (int j = 0; j < kNumHandJoints; ++j) {
      if (!in[j] || j == k) {
        EXPECT_LT((out.joints[j] - rest.joints[j]).norm(), 1e-12) << j;
      }
    }
  }
}

TEST(HandModel, KeypointsFollowTheSkeleton) {
  const HandModel& m = hand();
  HandPose pose = HandPose::Zero();
  pose.head<3>() = Eigen::Vector3d(0.2, 0.9, -0.4);
  for (int k = 1; k < kNumHandJoints; ++k) pose.segment<3>(3 * k) = 0.2 * Eigen::Vector3d(std::sin(k), std::cos(2 * k), 0.5);
  const Eigen::Vector3d trans(0.1, -0.2, 0.5);
  const HandOutput out = m.forward(pose, {}, trans);
  const auto rest = m.rest_joints();
  std::array<Eigen::Matrix3d, kNumHandJoints> g;
  for (int k = 0; k < kNumHandJoints; ++k) {
    const Eigen::Matrix3d r = rotation_from_axis_angle(pose.segment<3>(3 * k));
    const int p = m.parents()[k];
    g[k] = p < 0 ? r : Eigen::Matrix3d(g[p] * r);
    const Eigen::Vector3d expected =
        p < 0 ? Eigen::Vector3d(rest[0] + trans) : Eigen::Vector3d(out.joints[p] + g[p] * (rest[k] - rest[p]));
    EXPECT_LT((out.joints[k] - expected).norm(), 1e-12) << k;
    EXPECT_LT((out.keypoints[k] - out.joints[k]).norm(), 0.0 + 1e-15);
  }
  for (int t = 0; t < kNumFingers; ++t) {
    EXPECT_EQ(out.keypoints[kNumHandJoints + t], out.vertices[m.tip_vertices()[t]]);
    // The tip is rigidly carried by its distal joint (it is weighted to it alone or nearly so).
    const int k = finger_joint(kTipFingerOrder[t], 2);
    const Eigen::Vector3d local = m.rest_vertices()[m.tip_vertices()[t]] - rest[k];
    EXPECT_LT((out.keypoints[kNumHandJoints + t] - (out.joints[k] + g[k] * local)).norm(), 2e-3) << t;
  }
}

TEST(HandModel, AxisAngleRoundTrip) {
  for (const Eigen::Vector3d& aa : {Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(1e-10, 0, 0),
                                   Eigen::Vector3d(-2.0, 1.0, 0.5)}) {
    const Eigen::Matrix3d r = rotation_from_axis_angle(aa);
    EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_LT((axis_angle_from_rotation(r) - aa).norm(), 1e-9);
    EXPECT_LT((r - Eigen::Matrix3d(Eigen::AngleAxisd(aa.norm(), aa.normalized()))).norm(), 1e-12);
  }
}

TEST(HandModel, JointFramesAndLimits) {
  const HandModel& m = hand();
  EXPECT_TRUE(m.within_limits(HandPose::Zero()));
  for (int k = 1; k < kNumHandJoints; ++k) {
    const Eigen::Matrix3d& f = m.joint_frame(k);
    EXPECT_LT((f.transpose() * f - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_NEAR(f.determinant(), 1.0, 1e-9);
    HandPose pose = HandPose::Zero();
    m.set_joint_angles(pose, k, Eigen::Vector3d(0.3, -0.1, 0.05));
    EXPECT_LT((m.joint_angles(pose, k) - Eigen::Vector3d(0.3, -0.1, 0.05)).norm(), 1e-12);
    m.set_joint_angles(pose, k, Eigen::Vector3d(5.0, 5.0, -5.0));
    EXPECT_FALSE(m.within_limits(pose));
    const HandPose clamped = m.clamped_to_limits(pose);
    EXPECT_TRUE(m.within_limits(clamped));
    const Eigen::Vector3d expected(m.joint_limit(k).max.x(), m.joint_limit(k).max.y(), m.joint_limit(k).min.z());
    EXPECT_LT((m.joint_angles(clamped, k) - expected).norm(), 1e-12);
  }
  EXPECT_NEAR(m.palm_normal().y(), -1.0, 0.05);
  EXPECT_NEAR(m.finger_direction().x(), -1.0, 1e-6);
}

TEST(HandModel, PositiveFlexionCurlsTowardThePalm) {
  const HandModel& m = hand();
  const HandOutput rest = m.forward(HandPose::Zero());
  for (int f = 0; f < kNumFingers; ++f) {
    GraspSynergy syn;
    syn.flexion[f] = 1.0;
    const HandPose pose = m.pose_from_synergy(syn);
    EXPECT_TRUE(m.within_limits(pose));
    const HandOutput out = m.forward(pose);
    const int t = static_cast<int>(std::find(kTipFingerOrder.begin(), kTipFingerOrder.end(), f) - kTipFingerOrder.begin());
    const Eigen::Vector3d tip0 = rest.keypoints[kNumHandJoints + t], tip1 = out.keypoints[kNumHandJoints + t];
    EXPECT_LT((tip1 - m.palm_center()).norm(), (tip0 - m.palm_center()).norm() - 0.02) << kFingerNames[f];
    EXPECT_LT(tip1.dot(m.palm_normal()), tip0.dot(m.palm_normal()) + 0.03) << kFingerNames[f];
  }
  GraspSynergy opp;
  opp.thumb_opposition = 1.0;
  const HandOutput out = m.forward(m.pose_from_synergy(opp));
  // Opposition swings the thumb tip in front of the palm.
  EXPECT_GT((out.keypoints[16] - rest.keypoints[16]).dot(m.palm_normal()), 0.02);
}

TEST(HandModel, SpreadFansTheFingers) {
  const HandModel& m = hand();
  GraspSynergy syn;
  syn.spread = 1.0;
  const HandOutput out = m.forward(m.pose_from_synergy(syn));
  const HandOutput rest = m.forward(HandPose::Zero());
  const double d0 = (rest.keypoints[17] - rest.keypoints[20]).norm();  // index tip - pinky tip
  EXPECT_GT((out.keypoints[17] - out.keypoints[20]).norm(), d0 + 0.01);
}

TEST(HandModel, ShapeScalesAndStretchesFingers) {
  const HandModel& m = hand();
  ASSERT_EQ(m.num_shape_params(), 6);
  Eigen::VectorXd shape = Eigen::VectorXd::Zero(6);
  const HandOutput neutral = m.forward(HandPose::Zero(), shape);
  for (size_t i = 0; i < m.num_vertices(); ++i) ASSERT_LT((neutral.vertices[i] - m.rest_vertices()[i]).norm(), 1e-12);
  shape[0] = std::log(1.1);
  const HandOutput big = m.forward(HandPose::Zero(), shape);
  for (size_t i = 0; i < m.num_vertices(); i += 13) EXPECT_LT((big.vertices[i] - 1.1 * m.rest_vertices()[i]).norm(), 1e-9);
  shape.setZero();
  shape[1 + static_cast<int>(Finger::kIndex)] = std::log(1.2);
  const HandOutput longer = m.forward(HandPose::Zero(), shape);
  const double l0 = (neutral.keypoints[17] - neutral.joints[1]).norm();
  EXPECT_NEAR((longer.keypoints[17] - longer.joints[1]).norm() / l0, 1.2, 0.03);
  const auto in = subtree(m, 1);
  for (size_t v = 0; v < m.num_vertices(); ++v) {
    double w = 0;
    for (int j = 0; j < kNumHandJoints; ++j) if (in[j]) w += m.weights()(v, j);
    if (w == 0.0) {
      ASSERT_LT((longer.vertices[v] - neutral.vertices[v]).norm(), 1e-12);
    }
  }
}

TEST(HandModel, WithShapeEqualsForwardWithShape) {
  const HandModel& m = hand();
  Eigen::VectorXd shape(6);
  shape << std::log(0.92), std::log(1.05), std::log(0.95), std::log(1.07), std::log(0.93), std::log(1.04);
  const HandModel shaped = m.with_shape(shape);
  core::Rng rng(5);
  for (int trial = 0; trial < 3; ++trial) {
    GraspSynergy syn;
    for (auto& f : syn.flexion) f = rng.uniform(0.0, 1.0);
    syn.spread = rng.uniform(-1.0, 1.0);
    syn.thumb_opposition = rng.uniform(0.0, 1.0);
    const HandPose pose = m.pose_from_synergy(syn, Eigen::Vector3d(0.3, -0.2, 0.1));
    const HandOutput a = m.forward(pose, shape), b = shaped.forward(pose);
    for (size_t v = 0; v < m.num_vertices(); ++v) ASSERT_LT((a.vertices[v] - b.vertices[v]).norm(), 1e-12) << v;
    for (int k = 0; k < kNumHandKeypoints; ++k) EXPECT_LT((a.keypoints[k] - b.keypoints[k]).norm(), 1e-12);
  }
  EXPECT_NEAR((shaped.palm_center() - m.palm_center()).norm(), 0.0, 0.02);
}

TEST(HandModel, SkinColorsDeterministicAndOrdered) {
  const HandModel& m = hand();
  SkinTone light{.tone = 0.1}, dark{.tone = 0.9};
  const auto a = m.skin_colors(light, 7), b = m.skin_colors(light, 7), c = m.skin_colors(dark, 7);
  ASSERT_EQ(a.size(), m.num_vertices());
  EXPECT_EQ(a, b);
  double la = 0, lc = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE((a[i].array() >= 0).all() && (a[i].array() <= 1).all());
    la += a[i].sum();
    lc += c[i].sum();
  }
  EXPECT_GT(la, 2.0 * lc);
}

TEST(HandModel, NormalsPointOutOfTheFingers) {
  const HandModel& m = hand();
  const core::TriangleMesh mesh = hand_mesh(m, m.forward(HandPose::Zero()));
  const auto j = m.rest_joints();
  int total = 0, outward = 0;
  for (size_t v = 0; v < m.num_vertices(); ++v) {
    const int k = m.dominant_joint()[v];
    if (k == 0 || (k - 1) % 3 == 2) continue;  // palm and tips: no segment to compare with
    const Eigen::Vector3d a = j[k], b = j[k + 1], p = m.rest_vertices()[v];
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    const Eigen::Vector3d radial = p - (a + t * (b - a));
    ++total;
    if (radial.dot(mesh.normals[v].cast<double>()) > 0) ++outward;
  }
  EXPECT_GT(outward, 0.9 * total);
}

}  // namespace
}  // namespace host3r::datagen
