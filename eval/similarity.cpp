#include "eval/similarity.h"

#include <Eigen/SVD>

#include <cmath>

#include "core/util/check.h"

namespace host3r::eval {

Eigen::Matrix4d Similarity3::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = scale * rotation;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Similarity3 Similarity3::inverse() const {
  HOST3R_CHECK(scale > 0);
  Similarity3 inv;
  inv.scale = 1.0 / scale;
  inv.rotation = rotation.transpose();
  inv.translation = -inv.scale * (inv.rotation * translation);
  return inv;
}

Similarity3 umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                    bool with_scale) {
  HOST3R_CHECK(src.size() == dst.size());
  HOST3R_CHECK(!src.empty());
  const double n = static_cast<double>(src.size());
  Eigen::Vector3d mu_src = Eigen::Vector3d::Zero(), mu_dst = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    mu_src += src[i];
    mu_dst += dst[i];
  }
  mu_src /= n;
  mu_dst /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // sum (dst - mu_dst)(src - mu_src)^T
  double var_src = 0.0;
  for (size_t i = 0; i < src.size(); ++i) {
    const Eigen::Vector3d a = src[i] - mu_src;
    cov += (dst[i] - mu_dst) * a.transpose();
    var_src += a.squaredNorm();
  }
  Similarity3 out;
  if (var_src <= 0.0) {
    out.translation = mu_dst - mu_src;
    return out;
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1.0;
  out.rotation = svd.matrixU() * d * svd.matrixV().transpose();
  out.scale = with_scale ? (svd.singularValues().asDiagonal() * d).trace() / var_src : 1.0;
  out.translation = mu_dst - out.scale * (out.rotation * mu_src);
  return out;
}

double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d r = a.transpose() * b;
  const double cos_part = r.trace() - 1.0;  // 2 cos(theta)
  const Eigen::Vector3d axis(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));  // 2 sin(theta) n
  return std::atan2(axis.norm(), cos_part);
}

}  // namespace host3r::eval
