#pragma once
// Articulated hand models with MANO's interface: 16 joints, pose = 48 numbers, linear blend
// skinning, 21 keypoints. One type serves both the shipped open hand (cut from the CC0
// MakeHuman base mesh, see open_hand.h) and a user's own MANO (mano_model.h).
//
// Conventions (shared by every hand model here):
//  - Joints in MANO's order: 0 wrist; 1-3 index; 4-6 middle; 7-9 pinky; 10-12 ring;
//    13-15 thumb. Finger f (kIndex..kThumb, this same order) owns joints 1+3f, 2+3f, 3+3f;
//    the first has parent 0, the others the previous joint.
//  - Pose (48): global axis-angle (3) of the wrist, then one axis-angle per joint 1..15 (45),
//    each the rotation of the joint relative to its parent, its axes those of the rest frame
//    (MANO's convention: G_0 = [R_0 | J_0], G_k = G_parent [R_k | J_k - J_parent]).
//  - 21 keypoints: the 16 joints, then the fingertips in the order thumb, index, middle,
//    ring, pinky (MANO's common convention).
//  - Units metres, angles radians. Output vertices are in the "hand frame": the model's
//    rest frame with the global rotation applied about the wrist joint (plus `trans`).
//  - Joint frames: each joint k >= 1 has a rest-frame orthonormal basis F_k = [flex | abd |
//    twist]: twist along the bone, flex the axis whose positive rotation curls the finger
//    toward the palm, abd = twist x flex (positive abduction moves the finger toward the
//    flex axis side, i.e. toward the thumb for the four fingers). Joint angles q_k are the
//    components of the rotation vector in that frame: axis-angle_k = F_k q_k. Limits are a
//    box on q_k.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace host3r::datagen {

inline constexpr int kNumHandJoints = 16;
inline constexpr int kNumHandKeypoints = 21;
inline constexpr int kHandPoseSize = 48;
inline constexpr int kNumFingers = 5;

// Finger order of MANO's joints (not of the keypoint fingertips).
enum class Finger { kIndex = 0, kMiddle = 1, kPinky = 2, kRing = 3, kThumb = 4 };
inline constexpr std::array<const char*, kNumFingers> kFingerNames = {"index", "middle", "pinky", "ring",
                                                                       "thumb"};
// Joint index of segment s (0 proximal .. 2 distal) of finger f.
constexpr int finger_joint(int finger, int segment) { return 1 + 3 * finger + segment; }
// Keypoints 16..20 (thumb, index, middle, ring, pinky) as Finger values.
inline constexpr std::array<int, kNumFingers> kTipFingerOrder = {4, 0, 1, 3, 2};

using HandPose = Eigen::Matrix<double, kHandPoseSize, 1>;

// Everything an LBS hand needs. Open hand: the MANO-only arrays stay empty.
struct HandModelData {
  std::string name;
  std::vector<Eigen::Vector3d> vertices;  // rest template, metres
  std::vector<Eigen::Vector3i> faces;     // counter-clockwise seen from outside
  Eigen::MatrixXd weights;                // N x 16 skinning weights, rows sum to 1
  std::array<int, kNumHandJoints> parents{};  // parents[0] = -1
  std::vector<Eigen::Vector3d> joints;    // 16 rest joints (open hand; MANO regresses them)
  std::array<int, kNumFingers> tip_vertices{};  // thumb, index, middle, ring, pinky
  // MANO only (layout of datasets.md; row 3 v + c is coordinate c of vertex v):
  Eigen::MatrixXd shapedirs;         // 3N x S
  Eigen::MatrixXd posedirs;          // 3N x 135, feature = concat_k vec(R_k - I), row-major R
  Eigen::MatrixXd j_regressor;       // 16 x N
  Eigen::MatrixXd hands_components;  // 45 x 45 (rows = PCA components)
  Eigen::VectorXd hands_mean;        // 45
};

struct HandOutput {
  std::vector<Eigen::Vector3d> vertices;
  std::array<Eigen::Vector3d, kNumHandJoints> joints;
  std::array<Eigen::Vector3d, kNumHandKeypoints> keypoints;
  // world_from_rest transform of each joint (G'_k: applied to rest-pose points).
  std::array<Eigen::Matrix<double, 3, 4>, kNumHandJoints> skinning;
};

// Box limits on the joint angles q_k (flex, abd, twist), radians.
struct JointLimit {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(-3.2);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(3.2);
};

// A small space of grasp-like poses for sampling. flexion[f] in [0, 1] (0 = rest, 1 = a
// full curl), finger order of Finger; spread in [-1, 1] fans the fingers (+ apart);
// thumb_opposition in [0, 1] swings the thumb from beside the index to in front of the palm.
struct GraspSynergy {
  std::array<double, kNumFingers> flexion{};
  double spread = 0.0;
  double thumb_opposition = 0.0;
};

// Skin appearance: tone in [0, 1] (0 very light .. 1 very dark), redness and palm_lightening
// in [0, 1]; colours are linear RGB.
struct SkinTone {
  double tone = 0.4;
  double redness = 0.3;
  double palm_lightening = 0.5;
  double mottling = 0.03;  // per-vertex multiplicative noise amplitude
};

class HandModel {
 public:
  // The data must be consistent (loaders validate external files and throw InputError).
  explicit HandModel(HandModelData data);

  const std::string& name() const { return data_.name; }
  size_t num_vertices() const { return data_.vertices.size(); }
  const std::vector<Eigen::Vector3i>& faces() const { return data_.faces; }
  const std::vector<Eigen::Vector3d>& rest_vertices() const { return data_.vertices; }
  const std::array<int, kNumHandJoints>& parents() const { return data_.parents; }
  const std::array<int, kNumFingers>& tip_vertices() const { return data_.tip_vertices; }
  const Eigen::MatrixXd& weights() const { return data_.weights; }
  const HandModelData& data() const { return data_; }
  bool is_mano() const { return data_.j_regressor.size() > 0; }

  // Shape: MANO -> S betas. Open hand -> 6 numbers, 0 = neutral: shape[0] = log of the
  // overall scale (about the wrist), shape[1 + f] = log of finger f's length factor
  // (Finger order; phalanges stretch along their bones, the palm stays).
  int num_shape_params() const;
  // Rest joints for a shape (empty shape = neutral).
  std::array<Eigen::Vector3d, kNumHandJoints> rest_joints(const Eigen::VectorXd& shape = {}) const;

  // The same model with `shape` built into its rest pose: with_shape(b).forward(p) equals
  // forward(p, b) (to rounding), without the per-call shape blend; its palm, joint frames and
  // limits follow the shaped rest pose. Empty shape = a copy.
  HandModel with_shape(const Eigen::VectorXd& shape) const;

  // LBS. trans is added to every output point.
  HandOutput forward(const HandPose& pose, const Eigen::VectorXd& shape = {},
                     const Eigen::Vector3d& trans = Eigen::Vector3d::Zero()) const;

  // Joint frames and limits (see the header comment). k in 1..15.
  const Eigen::Matrix3d& joint_frame(int k) const { return frames_[k]; }
  const JointLimit& joint_limit(int k) const { return limits_[k]; }
  Eigen::Vector3d joint_angles(const HandPose& pose, int k) const;
  void set_joint_angles(HandPose& pose, int k, const Eigen::Vector3d& q) const;
  bool within_limits(const HandPose& pose, double tolerance = 1e-9) const;
  HandPose clamped_to_limits(const HandPose& pose) const;

  // Rest-frame palm: a point on the palm skin below the middle of the metacarpals and the
  // outward palm normal (the direction the fingers curl to). Neutral shape.
  const Eigen::Vector3d& palm_center() const { return palm_center_; }
  const Eigen::Vector3d& palm_normal() const { return palm_normal_; }
  // Unit vector wrist -> middle-finger root, and toward the thumb side (rest frame).
  const Eigen::Vector3d& finger_direction() const { return finger_dir_; }
  const Eigen::Vector3d& thumb_side() const { return thumb_side_; }

  // Synergy -> the 45 joint numbers (pose[3..47]); pose[0..2] = global_axis_angle.
  HandPose pose_from_synergy(const GraspSynergy& synergy,
                             const Eigen::Vector3d& global_axis_angle = Eigen::Vector3d::Zero()) const;
  // MANO's PCA pose: hands_mean + coeffs . hands_components[:n]. Requires a MANO model.
  HandPose pose_from_pca(const Eigen::VectorXd& coeffs,
                         const Eigen::Vector3d& global_axis_angle = Eigen::Vector3d::Zero()) const;

  // Vertex colours for a skin tone; deterministic in (tone, seed).
  std::vector<Eigen::Vector3f> skin_colors(const SkinTone& tone, uint64_t seed) const;

  // Dominant joint of each vertex (argmax of its weights), for per-link queries.
  const std::vector<int>& dominant_joint() const { return dominant_; }

 private:
  void compute_frames();

  HandModelData data_;
  // Sparse skinning weights, CSR: joints/weights of vertex v at [offsets_[v], offsets_[v+1]).
  std::vector<int> sparse_offsets_;
  std::vector<int> sparse_joints_;
  std::vector<double> sparse_weights_;
  std::vector<int> dominant_;
  std::array<Eigen::Matrix3d, kNumHandJoints> frames_;
  std::array<JointLimit, kNumHandJoints> limits_;
  Eigen::Vector3d palm_center_, palm_normal_, finger_dir_, thumb_side_;
};

// Rodrigues: rotation matrix of an axis-angle vector (exact at zero).
Eigen::Matrix3d rotation_from_axis_angle(const Eigen::Vector3d& axis_angle);
Eigen::Vector3d axis_angle_from_rotation(const Eigen::Matrix3d& rotation);

// The posed hand as a TriangleMesh (float), colours optional.
core::TriangleMesh hand_mesh(const HandModel& model, const HandOutput& output,
                             const std::vector<Eigen::Vector3f>& colors = {});

}  // namespace host3r::datagen
