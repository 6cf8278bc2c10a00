#include "render/lighting.h"

#include <algorithm>
#include <cmath>

namespace host3r::render {

std::array<float, 9> sh_basis(const Eigen::Vector3f& n) {
  const float x = n.x(), y = n.y(), z = n.z();
  return {0.282095f,         0.488603f * y,     0.488603f * z,
          0.488603f * x,     1.092548f * x * y, 1.092548f * y * z,
          0.315392f * (3.0f * z * z - 1.0f), 1.092548f * x * z, 0.546274f * (x * x - y * y)};
}

Eigen::Vector3f eval_sh(const ShCoefficients& sh, const Eigen::Vector3f& n) {
  const auto y = sh_basis(n);
  Eigen::Vector3f e = Eigen::Vector3f::Zero();
  for (int k = 0; k < 9; ++k) e += y[static_cast<size_t>(k)] * sh[static_cast<size_t>(k)];
  return e;
}

ShCoefficients sh_constant(const Eigen::Vector3f& rgb) {
  ShCoefficients sh;
  sh.fill(Eigen::Vector3f::Zero());
  sh[0] = rgb / 0.282095f;
  return sh;
}

ShCoefficients sh_irradiance_from_radiance(const ShCoefficients& radiance) {
  constexpr float kBand[3] = {1.0f, 2.0f / 3.0f, 0.25f};  // A_l / pi
  ShCoefficients out;
  for (size_t k = 0; k < 9; ++k) out[k] = radiance[k] * kBand[k == 0 ? 0 : (k < 4 ? 1 : 2)];
  return out;
}

float linear_to_srgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

float srgb_to_linear(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

}  // namespace host3r::render
