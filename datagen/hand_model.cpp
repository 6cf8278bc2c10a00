#include "datagen/hand_model.h"

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace host3r::datagen {

Eigen::Matrix3d rotation_from_axis_angle(const Eigen::Vector3d& axis_angle) {
  const double theta = axis_angle.norm();
  Eigen::Matrix3d k;
  k << 0, -axis_angle.z(), axis_angle.y(), axis_angle.z(), 0, -axis_angle.x(), -axis_angle.y(),
      axis_angle.x(), 0;
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() + k + 0.5 * k * k;
  const double a = std::sin(theta) / theta;
  const double b = (1.0 - std::cos(theta)) / (theta * theta);
  return Eigen::Matrix3d::Identity() + a * k + b * k * k;
}

Eigen::Vector3d axis_angle_from_rotation(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.angle() * aa.axis();
}

namespace {

Eigen::Vector3d orthogonal_part(const Eigen::Vector3d& v, const Eigen::Vector3d& unit) {
  return v - unit * unit.dot(v);
}

}  // namespace

HandModel::HandModel(HandModelData data) : data_(std::move(data)) {
  const int n = static_cast<int>(data_.vertices.size());
  HOST3R_CHECK(n > 0);
  HOST3R_CHECK(data_.weights.rows() == n && data_.weights.cols() == kNumHandJoints);
  HOST3R_CHECK(data_.parents[0] == -1);
  for (int k = 1; k < kNumHandJoints; ++k) HOST3R_CHECK(data_.parents[k] >= 0 && data_.parents[k] < k);
  if (data_.j_regressor.size() == 0) HOST3R_CHECK(data_.joints.size() == kNumHandJoints);
  for (int t : data_.tip_vertices) HOST3R_CHECK(t >= 0 && t < n);
  sparse_offsets_.assign(1, 0);
  dominant_.resize(n);
  for (int v = 0; v < n; ++v) {
    // Stored weights carry a few decimals; exact row sums make the rest pose exact.
    const double row_sum = data_.weights.row(v).sum();
    HOST3R_CHECK_MSG(row_sum > 0.0, "vertex {} has no skinning weight", v);
    data_.weights.row(v) /= row_sum;
    int best = 0;
    for (int k = 0; k < kNumHandJoints; ++k) {
      const double w = data_.weights(v, k);
      if (w > data_.weights(v, best)) best = k;
      if (w != 0.0) {
        sparse_joints_.push_back(k);
        sparse_weights_.push_back(w);
      }
    }
    dominant_[v] = best;
    sparse_offsets_.push_back(static_cast<int>(sparse_joints_.size()));
  }
  compute_frames();
}

int HandModel::num_shape_params() const {
  return is_mano() ? static_cast<int>(data_.shapedirs.cols()) : 1 + kNumFingers;
}

void HandModel::compute_frames() {
  const auto joints = rest_joints();
  finger_dir_ = (joints[finger_joint(1, 0)] - joints[0]).normalized();
  thumb_side_ = orthogonal_part(joints[finger_joint(0, 0)] - joints[finger_joint(2, 0)], finger_dir_).normalized();
  palm_normal_ = thumb_side_.cross(finger_dir_).normalized();

  frames_[0].setIdentity();
  for (int f = 0; f < kNumFingers; ++f) {
    const bool thumb = f == static_cast<int>(Finger::kThumb);
    // The thumb curls across the palm toward the little finger, not straight down.
    const Eigen::Vector3d curl = thumb ? Eigen::Vector3d((palm_normal_ - 0.8 * thumb_side_).normalized())
                                       : palm_normal_;
    const int tip_slot = static_cast<int>(std::find(kTipFingerOrder.begin(), kTipFingerOrder.end(), f) -
                                          kTipFingerOrder.begin());
    for (int s = 0; s < 3; ++s) {
      const int k = finger_joint(f, s);
      const Eigen::Vector3d end =
          s < 2 ? joints[k + 1] : data_.vertices[data_.tip_vertices[tip_slot]];
      const Eigen::Vector3d twist = (end - joints[k]).normalized();
      const Eigen::Vector3d flex = twist.cross(orthogonal_part(curl, twist)).normalized();
      const Eigen::Vector3d abd = twist.cross(flex);
      frames_[k].col(0) = flex;
      frames_[k].col(1) = abd;
      frames_[k].col(2) = twist;
      JointLimit& lim = limits_[k];
      if (!thumb) {
        const double flex_max[3] = {1.65, 1.9, 1.45};
        const double flex_min[3] = {-0.35, -0.05, -0.1};
        const double abd_max[3] = {0.4, 0.06, 0.06};
        const double twist_max[3] = {0.2, 0.08, 0.08};
        lim.min = Eigen::Vector3d(flex_min[s], -abd_max[s], -twist_max[s]);
        lim.max = Eigen::Vector3d(flex_max[s], abd_max[s], twist_max[s]);
      } else {
        const double flex_max[3] = {1.2, 1.1, 1.5};
        const double flex_min[3] = {-0.6, -0.2, -0.35};
        const double abd_max[3] = {1.3, 0.25, 0.1};
        const double twist_max[3] = {1.3, 0.3, 0.1};
        lim.min = Eigen::Vector3d(flex_min[s], -abd_max[s], -twist_max[s]);
        lim.max = Eigen::Vector3d(flex_max[s], abd_max[s], twist_max[s]);
      }
    }
  }

  Eigen::Vector3d mcp_mean = Eigen::Vector3d::Zero();
  for (int f = 0; f < 4; ++f) mcp_mean += joints[finger_joint(f, 0)] / 4.0;
  const Eigen::Vector3d center = 0.5 * (joints[0] + mcp_mean);
  const double radius = 0.3 * (mcp_mean - joints[0]).norm();
  double depth = 0.0;
  for (const auto& v : data_.vertices) {
    const Eigen::Vector3d d = v - center;
    if (orthogonal_part(d, palm_normal_).norm() < radius) depth = std::max(depth, d.dot(palm_normal_));
  }
  palm_center_ = center + depth * palm_normal_;
}

std::array<Eigen::Vector3d, kNumHandJoints> HandModel::rest_joints(const Eigen::VectorXd& shape) const {
  std::array<Eigen::Vector3d, kNumHandJoints> j;
  if (is_mano()) {
    const int n = static_cast<int>(num_vertices());
    Eigen::VectorXd v(3 * n);
    for (int i = 0; i < n; ++i) v.segment<3>(3 * i) = data_.vertices[i];
    if (shape.size() > 0) v += data_.shapedirs.leftCols(shape.size()) * shape;
    for (int k = 0; k < kNumHandJoints; ++k) {
      j[k].setZero();
      for (int i = 0; i < n; ++i) j[k] += data_.j_regressor(k, i) * v.segment<3>(3 * i);
    }
    return j;
  }
  for (int k = 0; k < kNumHandJoints; ++k) j[k] = data_.joints[k];
  if (shape.size() == 0) return j;
  HOST3R_CHECK(shape.size() == num_shape_params());
  for (int f = 0; f < kNumFingers; ++f) {
    const double lambda = std::exp(shape[1 + f]);
    for (int s = 1; s < 3; ++s) {
      const int k = finger_joint(f, s);
      j[k] = j[k - 1] + lambda * (data_.joints[k] - data_.joints[k - 1]);
    }
  }
  const double scale = std::exp(shape[0]);
  for (auto& p : j) p = j[0] + scale * (p - j[0]);
  return j;
}

HandModel HandModel::with_shape(const Eigen::VectorXd& shape) const {
  if (shape.size() == 0) return *this;
  HandModelData d = data_;
  d.vertices = forward(HandPose::Zero(), shape).vertices;  // identity rotations: the shaped rest
  if (!is_mano()) {
    const auto joints = rest_joints(shape);
    d.joints.assign(joints.begin(), joints.end());
  }  // MANO regresses its joints from the (now shaped) template
  return HandModel(std::move(d));
}

HandOutput HandModel::forward(const HandPose& pose, const Eigen::VectorXd& shape,
                              const Eigen::Vector3d& trans) const {
  const int n = static_cast<int>(num_vertices());
  HOST3R_CHECK_MSG(shape.size() == 0 || shape.size() <= num_shape_params(), "shape has {} numbers, model takes {}",
                   shape.size(), num_shape_params());
  HandOutput out;
  const auto joints = rest_joints(shape);

  // Shaped rest vertices.
  std::vector<Eigen::Vector3d> v_rest(data_.vertices);
  if (is_mano()) {
    if (shape.size() > 0) {
      const Eigen::VectorXd dv = data_.shapedirs.leftCols(shape.size()) * shape;
      for (int i = 0; i < n; ++i) v_rest[i] += dv.segment<3>(3 * i);
    }
  } else if (shape.size() > 0) {
    HOST3R_CHECK(shape.size() == num_shape_params());
    std::array<Eigen::Matrix3d, kNumHandJoints> stretch;
    stretch[0].setIdentity();
    for (int f = 0; f < kNumFingers; ++f) {
      const double lambda = std::exp(shape[1 + f]);
      for (int s = 0; s < 3; ++s) {
        const Eigen::Vector3d d = frames_[finger_joint(f, s)].col(2);
        stretch[finger_joint(f, s)] = Eigen::Matrix3d::Identity() + (lambda - 1.0) * d * d.transpose();
      }
    }
    const double scale = std::exp(shape[0]);
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      for (int e = sparse_offsets_[i]; e < sparse_offsets_[i + 1]; ++e) {
        const int k = sparse_joints_[e];
        // Joint k's new position before the overall scale is applied.
        const Eigen::Vector3d jk = data_.joints[0] + (joints[k] - data_.joints[0]) / scale;
        p += sparse_weights_[e] * (jk + stretch[k] * (data_.vertices[i] - data_.joints[k]));
      }
      v_rest[i] = data_.joints[0] + scale * (p - data_.joints[0]);
    }
  }

  std::array<Eigen::Matrix3d, kNumHandJoints> rot;
  for (int k = 0; k < kNumHandJoints; ++k) rot[k] = rotation_from_axis_angle(pose.segment<3>(3 * k));

  if (data_.posedirs.size() > 0) {
    Eigen::VectorXd feature(9 * (kNumHandJoints - 1));
    for (int k = 1; k < kNumHandJoints; ++k) {
      const Eigen::Matrix3d d = rot[k] - Eigen::Matrix3d::Identity();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) feature[9 * (k - 1) + 3 * r + c] = d(r, c);
    }
    const Eigen::VectorXd dv = data_.posedirs * feature;
    for (int i = 0; i < n; ++i) v_rest[i] += dv.segment<3>(3 * i);
  }

  std::array<Eigen::Matrix3d, kNumHandJoints> g_rot;
  std::array<Eigen::Vector3d, kNumHandJoints> g_t;
  for (int k = 0; k < kNumHandJoints; ++k) {
    const int p = data_.parents[k];
    if (p < 0) {
      g_rot[k] = rot[k];
      g_t[k] = joints[k];
    } else {
      g_rot[k] = g_rot[p] * rot[k];
      g_t[k] = g_rot[p] * (joints[k] - joints[p]) + g_t[p];
    }
    out.joints[k] = g_t[k] + trans;
    out.skinning[k].leftCols<3>() = g_rot[k];
    out.skinning[k].col(3) = g_t[k] - g_rot[k] * joints[k] + trans;
  }

  out.vertices.resize(n);
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix<double, 3, 4> a = Eigen::Matrix<double, 3, 4>::Zero();
    for (int e = sparse_offsets_[i]; e < sparse_offsets_[i + 1]; ++e)
      a += sparse_weights_[e] * out.skinning[sparse_joints_[e]];
    out.vertices[i] = a.leftCols<3>() * v_rest[i] + a.col(3);
  }
  for (int k = 0; k < kNumHandJoints; ++k) out.keypoints[k] = out.joints[k];
  for (int t = 0; t < kNumFingers; ++t) out.keypoints[kNumHandJoints + t] = out.vertices[data_.tip_vertices[t]];
  return out;
}

Eigen::Vector3d HandModel::joint_angles(const HandPose& pose, int k) const {
  HOST3R_CHECK(k >= 1 && k < kNumHandJoints);
  return frames_[k].transpose() * pose.segment<3>(3 * k);
}

void HandModel::set_joint_angles(HandPose& pose, int k, const Eigen::Vector3d& q) const {
  HOST3R_CHECK(k >= 1 && k < kNumHandJoints);
  pose.segment<3>(3 * k) = frames_[k] * q;
}

bool HandModel::within_limits(const HandPose& pose, double tolerance) const {
  for (int k = 1; k < kNumHandJoints; ++k) {
    const Eigen::Vector3d q = joint_angles(pose, k);
    if ((q.array() < limits_[k].min.array() - tolerance).any()) return false;
    if ((q.array() > limits_[k].max.array() + tolerance).any()) return false;
  }
  return true;
}

HandPose HandModel::clamped_to_limits(const HandPose& pose) const {
  HandPose out = pose;
  for (int k = 1; k < kNumHandJoints; ++k)
    set_joint_angles(out, k, joint_angles(pose, k).cwiseMax(limits_[k].min).cwiseMin(limits_[k].max));
  return out;
}

HandPose HandModel::pose_from_synergy(const GraspSynergy& syn, const Eigen::Vector3d& global_axis_angle) const {
  HandPose pose = HandPose::Zero();
  pose.head<3>() = global_axis_angle;
  const double finger_flex[3] = {1.45, 1.7, 1.2};
  const double spread_sign[4] = {1.0, 0.15, -1.0, -0.5};  // index, middle, pinky, ring
  for (int f = 0; f < 4; ++f) {
    const double s = std::clamp(syn.flexion[f], 0.0, 1.0);
    for (int seg = 0; seg < 3; ++seg) {
      Eigen::Vector3d q(s * finger_flex[seg], 0.0, 0.0);
      if (seg == 0) q.y() = 0.3 * std::clamp(syn.spread, -1.0, 1.0) * spread_sign[f];
      set_joint_angles(pose, finger_joint(f, seg), q);
    }
  }
  const int thumb = static_cast<int>(Finger::kThumb);
  const double st = std::clamp(syn.flexion[thumb], 0.0, 1.0);
  const double opp = std::clamp(syn.thumb_opposition, 0.0, 1.0);
  // Opposition: swing about the hand's long axis, turning the thumb from the side to the palm.
  const Eigen::Vector3d opp_axis = thumb_side_.cross(palm_normal_).normalized();
  const int cmc = finger_joint(thumb, 0);
  Eigen::Vector3d aa = 1.1 * opp * opp_axis + 0.45 * st * frames_[cmc].col(0);
  pose.segment<3>(3 * cmc) = aa;
  set_joint_angles(pose, finger_joint(thumb, 1), Eigen::Vector3d(0.8 * st, 0, 0));
  set_joint_angles(pose, finger_joint(thumb, 2), Eigen::Vector3d(1.1 * st, 0, 0));
  return clamped_to_limits(pose);
}

HandPose HandModel::pose_from_pca(const Eigen::VectorXd& coeffs, const Eigen::Vector3d& global_axis_angle) const {
  HOST3R_CHECK_MSG(data_.hands_components.rows() > 0, "model '{}' has no PCA pose space", data_.name);
  HOST3R_CHECK(coeffs.size() <= data_.hands_components.rows());
  HandPose pose = HandPose::Zero();
  pose.head<3>() = global_axis_angle;
  // Plain loops: Eigen's AVX-512 row-major GEMV trips a GCC 12 -Wmaybe-uninitialized false positive.
  for (int i = 0; i < 45; ++i) {
    double value = data_.hands_mean[i];
    for (Eigen::Index c = 0; c < coeffs.size(); ++c) value += coeffs[c] * data_.hands_components(c, i);
    pose[3 + i] = value;
  }
  return pose;
}

std::vector<Eigen::Vector3f> HandModel::skin_colors(const SkinTone& tone, uint64_t seed) const {
  core::TriangleMesh rest;
  rest.vertices.reserve(num_vertices());
  for (const auto& v : data_.vertices) rest.vertices.push_back(v.cast<float>());
  rest.faces = data_.faces;
  core::compute_vertex_normals(rest);
  // Linear-RGB albedos of light and dark skin (from sRGB ~ (236,192,168) and (92,56,42)).
  const Eigen::Vector3d light(0.84, 0.53, 0.39);
  const Eigen::Vector3d dark(0.107, 0.039, 0.023);
  const double t = std::clamp(tone.tone, 0.0, 1.0);
  Eigen::Vector3d base = (1.0 - t) * light + t * dark;
  base.x() *= 1.0 + 0.15 * std::clamp(tone.redness, 0.0, 1.0);
  base.z() *= 1.0 - 0.15 * std::clamp(tone.redness, 0.0, 1.0);
  const Eigen::Vector3d palm_color = base + 0.6 * std::clamp(tone.palm_lightening, 0.0, 1.0) * (light - base);
  core::Rng rng(seed, 0x5c1);
  std::vector<Eigen::Vector3f> colors(num_vertices());
  for (size_t i = 0; i < num_vertices(); ++i) {
    const double facing = std::clamp(rest.normals[i].cast<double>().dot(palm_normal_), 0.0, 1.0);
    Eigen::Vector3d c = (1.0 - facing) * base + facing * palm_color;
    c *= 1.0 + tone.mottling * rng.normal();
    colors[i] = c.cwiseMax(0.0).cwiseMin(1.0).cast<float>();
  }
  return colors;
}

core::TriangleMesh hand_mesh(const HandModel& model, const HandOutput& output,
                             const std::vector<Eigen::Vector3f>& colors) {
  core::TriangleMesh mesh;
  mesh.name = model.name();
  mesh.vertices.reserve(output.vertices.size());
  for (const auto& v : output.vertices) mesh.vertices.push_back(v.cast<float>());
  mesh.faces = model.faces();
  mesh.colors = colors;
  core::compute_vertex_normals(mesh);
  return mesh;
}

}  // namespace host3r::datagen
