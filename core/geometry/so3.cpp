#include "core/geometry/so3.h"

#include "core/util/check.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>
#include <numbers>

namespace host3r::core::so3 {

namespace {
constexpr double kSmallAngle = 1e-4;
// Within this distance of pi, theta / sin(theta) amplifies the rounding of R - R^T (by 1/sin),
// so the axis is read from the symmetric part instead, which is well conditioned there.
constexpr double kNearPi = 0.5;
}  // namespace

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return m;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& m) {
  return 0.5 * Eigen::Vector3d(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

Eigen::Matrix3d exp(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  double a;  // sin(theta) / theta
  double b;  // (1 - cos(theta)) / theta^2
  if (theta < kSmallAngle) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  const Eigen::Matrix3d w_hat = hat(w);
  return Eigen::Matrix3d::Identity() + a * w_hat + b * w_hat * w_hat;
}

double angle(const Eigen::Matrix3d& r) {
  const double s = vee(r).norm();
  const double c = 0.5 * (r.trace() - 1.0);
  return std::atan2(s, c);
}

Eigen::Vector3d log(const Eigen::Matrix3d& r) {
  const double theta = angle(r);
  const Eigen::Vector3d v = vee(r);  // sin(theta) * axis
  if (theta < kSmallAngle) return (1.0 + theta * theta / 6.0) * v;
  if (theta < std::numbers::pi - kNearPi) return (theta / std::sin(theta)) * v;
  // (R + R^T) / 2 - cos(theta) I = (1 - cos(theta)) n n^T: the best-conditioned column gives n,
  // the antisymmetric part gives its sign.
  const Eigen::Matrix3d b = 0.5 * (r + r.transpose()) - std::cos(theta) * Eigen::Matrix3d::Identity();
  int k = 0;
  b.diagonal().maxCoeff(&k);
  Eigen::Vector3d n = b.col(k).normalized();
  if (n.dot(v) < 0.0) n = -n;
  return theta * n;
}

double geodesic_distance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return angle(a.transpose() * b);
}

namespace {
// Coefficients of Jl(w) = I + a W + b W^2.
void jacobian_coefficients(double theta, double* a, double* b) {
  const double t2 = theta * theta;
  if (theta < kSmallAngle) {
    *a = 0.5 - t2 / 24.0;
    *b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    *a = (1.0 - std::cos(theta)) / t2;
    *b = (theta - std::sin(theta)) / (t2 * theta);
  }
}

// Coefficient c of Jl^-1(w) = I - W / 2 + c W^2, written with cot(theta/2) so it stays
// finite at theta = pi.
double inverse_jacobian_coefficient(double theta) {
  const double t2 = theta * theta;
  if (theta < kSmallAngle) return 1.0 / 12.0 + t2 / 720.0;
  return 1.0 / t2 - 1.0 / (2.0 * theta * std::tan(0.5 * theta));
}
}  // namespace

Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& w) {
  double a, b;
  jacobian_coefficients(w.norm(), &a, &b);
  const Eigen::Matrix3d w_hat = hat(w);
  return Eigen::Matrix3d::Identity() + a * w_hat + b * w_hat * w_hat;
}

Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& w) { return left_jacobian(-w); }

Eigen::Matrix3d left_jacobian_inverse(const Eigen::Vector3d& w) {
  const double c = inverse_jacobian_coefficient(w.norm());
  const Eigen::Matrix3d w_hat = hat(w);
  return Eigen::Matrix3d::Identity() - 0.5 * w_hat + c * w_hat * w_hat;
}

Eigen::Matrix3d right_jacobian_inverse(const Eigen::Vector3d& w) { return left_jacobian_inverse(-w); }

Eigen::Matrix3d project_to_rotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0.0) u.col(2) = -u.col(2);
  return u * v.transpose();
}

bool is_rotation(const Eigen::Matrix3d& r, double tol) {
  if (!r.allFinite()) return false;
  return (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= tol &&
         r.determinant() > 0.0;
}

Eigen::Vector4d to_quaternion_wxyz(const Eigen::Matrix3d& r) {
  const double tr = r.trace();
  Eigen::Vector4d q;
  if (tr >= r(0, 0) && tr >= r(1, 1) && tr >= r(2, 2)) {
    const double w = 0.5 * std::sqrt(1.0 + tr);
    const double s = 0.25 / w;
    q << w, (r(2, 1) - r(1, 2)) * s, (r(0, 2) - r(2, 0)) * s, (r(1, 0) - r(0, 1)) * s;
  } else if (r(0, 0) >= r(1, 1) && r(0, 0) >= r(2, 2)) {
    const double x = 0.5 * std::sqrt(1.0 + r(0, 0) - r(1, 1) - r(2, 2));
    const double s = 0.25 / x;
    q << (r(2, 1) - r(1, 2)) * s, x, (r(0, 1) + r(1, 0)) * s, (r(0, 2) + r(2, 0)) * s;
  } else if (r(1, 1) >= r(2, 2)) {
    const double y = 0.5 * std::sqrt(1.0 - r(0, 0) + r(1, 1) - r(2, 2));
    const double s = 0.25 / y;
    q << (r(0, 2) - r(2, 0)) * s, (r(0, 1) + r(1, 0)) * s, y, (r(1, 2) + r(2, 1)) * s;
  } else {
    const double z = 0.5 * std::sqrt(1.0 - r(0, 0) - r(1, 1) + r(2, 2));
    const double s = 0.25 / z;
    q << (r(1, 0) - r(0, 1)) * s, (r(0, 2) + r(2, 0)) * s, (r(1, 2) + r(2, 1)) * s, z;
  }
  if (q[0] < 0.0) q = -q;
  return q.normalized();
}

Eigen::Matrix3d from_quaternion_wxyz(const Eigen::Vector4d& q_in) {
  const double n = q_in.norm();
  HOST3R_CHECK_MSG(n > 0.0 && std::isfinite(n), "quaternion must be finite and non-zero");
  const Eigen::Vector4d q = q_in / n;
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Eigen::Matrix3d r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return r;
}

Eigen::Matrix3d random_rotation(Rng& rng) {
  Eigen::Vector4d q;
  do {
    q << rng.normal(), rng.normal(), rng.normal(), rng.normal();
  } while (q.norm() < 1e-6);
  return from_quaternion_wxyz(q);
}

Eigen::Matrix3d random_perturbation(Rng& rng, double sigma) {
  const Eigen::Vector3d n(rng.normal(), rng.normal(), rng.normal());
  return exp(sigma * n);
}

}  // namespace host3r::core::so3
