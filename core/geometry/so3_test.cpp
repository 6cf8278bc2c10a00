#include "core/geometry/so3.h"

#include "core/util/rng.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <numbers>

namespace host3r::core {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Vector3d random_unit(Rng& rng) {
  return Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
}

TEST(So3, HatVeeRoundTripAndCrossProduct) {
  Rng rng(1);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d w(rng.normal(), rng.normal(), rng.normal());
    const Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
    EXPECT_LT((so3::vee(so3::hat(w)) - w).norm(), 1e-15);
    EXPECT_LT((so3::hat(w) * v - w.cross(v)).norm(), 1e-14);
  }
}

TEST(So3, ExpMatchesEigenAngleAxis) {
  Rng rng(2);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d axis = random_unit(rng);
    const double theta = rng.uniform(0.0, kPi);
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(theta, axis).toRotationMatrix();
    EXPECT_LT((so3::exp(theta * axis) - expected).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(So3, ExpLogRoundTripWithoutNoise) {
  Rng rng(3);
  // Generic angles, tiny angles (Taylor branch), and angles within 1e-12 .. 1e-3 of pi.
  const double angles[] = {0.0, 1e-12, 1e-8, 9e-5, 1.1e-4, 1e-3, 0.5, 1.0, 2.0, 3.0,
                           kPi - 1e-2, kPi - 1.1e-3, kPi - 9e-4, kPi - 1e-6, kPi - 1e-10, kPi};
  for (double theta : angles) {
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d w = theta * random_unit(rng);
      const Eigen::Matrix3d r = so3::exp(w);
      ASSERT_TRUE(so3::is_rotation(r, 1e-14)) << theta;
      const Eigen::Vector3d w2 = so3::log(r);
      EXPECT_NEAR(w2.norm(), theta, 1e-12) << theta;
      // At exactly pi, +w and -w are the same rotation: compare rotations there.
      EXPECT_LT((so3::exp(w2) - r).cwiseAbs().maxCoeff(), 1e-13) << theta;
      if (theta < kPi - 1e-6) {
        EXPECT_LT((w2 - w).norm(), 1e-12) << theta;
      }
    }
  }
}

TEST(So3, AngleAndGeodesicDistance) {
  Rng rng(4);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Matrix3d a = so3::random_rotation(rng);
    const double theta = rng.uniform(0.0, kPi);
    const Eigen::Matrix3d b = a * so3::exp(theta * random_unit(rng));
    EXPECT_NEAR(so3::geodesic_distance(a, b), theta, 1e-12);
    EXPECT_NEAR(so3::geodesic_distance(b, a), theta, 1e-12);
  }
  EXPECT_NEAR(so3::angle(so3::exp(Eigen::Vector3d(1e-9, 0, 0))), 1e-9, 1e-20);
}

// Central differences of the defining relations
//   log(exp(w)^T exp(w + eps e_k)) / eps -> Jr(w) e_k,  log(exp(w + eps e_k) exp(w)^T) / eps -> Jl(w) e_k.
TEST(So3, JacobiansMatchCentralDifferences) {
  Rng rng(5);
  const double h = 1e-6;
  for (double theta : {1e-6, 0.3, 1.5, 3.0}) {
    const Eigen::Vector3d w = theta * random_unit(rng);
    const Eigen::Matrix3d r = so3::exp(w);
    Eigen::Matrix3d jr_num, jl_num;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
      const Eigen::Matrix3d rp = so3::exp(w + e), rm = so3::exp(w - e);
      jr_num.col(k) = (so3::log(r.transpose() * rp) - so3::log(r.transpose() * rm)) / (2 * h);
      jl_num.col(k) = (so3::log(rp * r.transpose()) - so3::log(rm * r.transpose())) / (2 * h);
    }
    EXPECT_LT((jr_num - so3::right_jacobian(w)).cwiseAbs().maxCoeff(), 1e-8) << theta;
    EXPECT_LT((jl_num - so3::left_jacobian(w)).cwiseAbs().maxCoeff(), 1e-8) << theta;
    EXPECT_LT((so3::right_jacobian(w) * so3::right_jacobian_inverse(w) - Eigen::Matrix3d::Identity())
                  .cwiseAbs().maxCoeff(), 1e-12) << theta;
    EXPECT_LT((so3::left_jacobian(w) * so3::left_jacobian_inverse(w) - Eigen::Matrix3d::Identity())
                  .cwiseAbs().maxCoeff(), 1e-12) << theta;
  }
  // The inverse Jacobian stays finite at pi.
  EXPECT_TRUE(so3::right_jacobian_inverse(Eigen::Vector3d(kPi, 0, 0)).allFinite());
}

TEST(So3, QuaternionRoundTripAndOrder) {
  // 90 degrees about z: (w, x, y, z) = (cos 45, 0, 0, sin 45).
  const Eigen::Vector4d q = so3::to_quaternion_wxyz(so3::exp(Eigen::Vector3d(0, 0, kPi / 2)));
  EXPECT_NEAR(q[0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q[3], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q[1], 0.0, 1e-15);
  Rng rng(6);
  for (int i = 0; i < 100; ++i) {
    // Include rotations near pi, where the w-first branch of Shepperd's method is ill-posed.
    const Eigen::Matrix3d r =
        i % 2 ? so3::random_rotation(rng) : so3::exp((kPi - 1e-9 * i) * random_unit(rng));
    const Eigen::Vector4d qi = so3::to_quaternion_wxyz(r);
    EXPECT_GE(qi[0], 0.0);
    EXPECT_NEAR(qi.norm(), 1.0, 1e-15);
    EXPECT_LT((so3::from_quaternion_wxyz(qi) - r).cwiseAbs().maxCoeff(), 1e-14);
    const Eigen::Quaterniond eq(r);
    EXPECT_NEAR(std::abs(eq.w() * qi[0] + eq.x() * qi[1] + eq.y() * qi[2] + eq.z() * qi[3]), 1.0, 1e-14);
  }
}

TEST(So3, RandomRotationIsUniform) {
  // Under the Haar measure the angle has density (1 - cos t) / pi and every entry of R has
  // mean zero.
  Rng rng(7);
  const int n = 20000;
  double mean_cos = 0.0;
  Eigen::Matrix3d mean = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d r = so3::random_rotation(rng);
    ASSERT_TRUE(so3::is_rotation(r, 1e-12));
    mean_cos += std::cos(so3::angle(r)) / n;
    mean += r / n;
  }
  // E[cos t] = integral cos t (1 - cos t) / pi dt over [0, pi] = -1/2; sd per sample < 1.
  EXPECT_NEAR(mean_cos, -0.5, 0.03);
  EXPECT_LT(mean.cwiseAbs().maxCoeff(), 0.03);
}

TEST(So3, RandomRotationDeterministicSeed) {
  Rng a(42, 3), b(42, 3);
  for (int i = 0; i < 10; ++i) {
    const Eigen::Matrix3d ra = so3::random_rotation(a), rb = so3::random_rotation(b);
    EXPECT_EQ(0, std::memcmp(ra.data(), rb.data(), sizeof(double) * 9));
  }
}

TEST(So3, ProjectToRotation) {
  Rng rng(8);
  const Eigen::Matrix3d r = so3::random_rotation(rng);
  Eigen::Matrix3d noisy = r;
  for (int i = 0; i < 9; ++i) noisy.data()[i] += 1e-3 * rng.normal();
  const Eigen::Matrix3d p = so3::project_to_rotation(noisy);
  EXPECT_TRUE(so3::is_rotation(p, 1e-12));
  EXPECT_LT(so3::geodesic_distance(p, r), 5e-3);
  EXPECT_TRUE(so3::is_rotation(so3::project_to_rotation(-Eigen::Matrix3d::Identity()), 1e-12));
}

}  // namespace
}  // namespace host3r::core
