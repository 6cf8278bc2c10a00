#include "render/lighting.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/util/rng.h"

namespace host3r::render {
namespace {

Eigen::Vector3f random_unit(core::Rng& rng) {
  Eigen::Vector3f v(float(rng.normal()), float(rng.normal()), float(rng.normal()));
  return v.normalized();
}

TEST(SphericalHarmonics, ConstantEnvironmentIsConstant) {
  const ShCoefficients sh = sh_constant({0.2f, 0.5f, 0.9f});
  core::Rng rng(1, 0);
  for (int i = 0; i < 50; ++i) EXPECT_TRUE(eval_sh(sh, random_unit(rng)).isApprox(Eigen::Vector3f(0.2f, 0.5f, 0.9f), 1e-5f));
}

TEST(SphericalHarmonics, BasisIsOrthonormalOnTheSphere) {
  // Monte Carlo check of int Y_i Y_j = delta_ij (4 pi times the mean over uniform directions).
  core::Rng rng(2, 0);
  constexpr int kSamples = 200000;
  Eigen::Matrix<double, 9, 9> gram = Eigen::Matrix<double, 9, 9>::Zero();
  for (int s = 0; s < kSamples; ++s) {
    const auto y = sh_basis(random_unit(rng));
    for (int i = 0; i < 9; ++i)
      for (int j = 0; j < 9; ++j) gram(i, j) += double(y[size_t(i)]) * double(y[size_t(j)]);
  }
  gram *= 4 * std::numbers::pi / kSamples;
  EXPECT_LT((gram - Eigen::Matrix<double, 9, 9>::Identity()).cwiseAbs().maxCoeff(), 0.02);
}

TEST(SphericalHarmonics, IrradianceOfDirectionalLobeMatchesClampedCosine) {
  // Radiance L(w) = max(0, w.z) has irradiance/pi E(n) ~ (1 + n.z)^2 / 4 ... compare the SH
  // projection's convolution against numerical integration of max(0, n.w) L(w) / pi at a few n.
  core::Rng rng(3, 0);
  constexpr int kSamples = 200000;
  ShCoefficients radiance;
  radiance.fill(Eigen::Vector3f::Zero());
  std::vector<Eigen::Vector3f> dirs(kSamples);
  for (auto& d : dirs) d = random_unit(rng);
  for (const auto& d : dirs) {
    const auto y = sh_basis(d);
    const float l = std::max(0.0f, d.z());
    for (size_t k = 0; k < 9; ++k) radiance[k] += Eigen::Vector3f::Constant(l * y[k] * float(4 * std::numbers::pi / kSamples));
  }
  const ShCoefficients irradiance = sh_irradiance_from_radiance(radiance);
  for (const Eigen::Vector3f& n : {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, 0.6f, 0.8f)}) {
    double e = 0;
    for (const auto& d : dirs) e += std::max(0.0f, d.z()) * std::max(0.0f, n.dot(d));
    e *= 4 * std::numbers::pi / kSamples / std::numbers::pi;
    // Order-2 SH reproduces the clamped-cosine convolution to within a few percent.
    EXPECT_NEAR(eval_sh(irradiance, n).x(), e, 0.03) << n.transpose();
  }
}

TEST(Srgb, RoundTripAndKnownValues) {
  EXPECT_NEAR(linear_to_srgb(0.5f), 0.7354f, 1e-4f);
  EXPECT_NEAR(srgb_to_linear(0.7354f), 0.5f, 1e-4f);
  for (float x = 0; x <= 1.0f; x += 0.05f) EXPECT_NEAR(srgb_to_linear(linear_to_srgb(x)), x, 1e-5f);
}

}  // namespace
}  // namespace host3r::render
