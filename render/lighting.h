#pragma once
// Appearance model of the renderer: materials, spherical-harmonics environment light and
// directional / point lights. All colours are linear RGB; the renderer encodes its colour
// output to sRGB (IEC 61966-2-1) at the end.
//
// Shading of a surface point with albedo a, unit normal n (world frame), view direction v:
//   colour = a * (E(n) + sum_lights c_l max(0, n.l)) + k_s * sum_lights c_l max(0, n.h)^shininess
// where h = normalize(l + v) (Blinn-Phong) and, for point lights, c_l = colour / distance^2.
// E(n) = sum_k sh[k] Y_k(n) is the diffuse (cosine-convolved, divided by pi) irradiance of the
// environment in the real SH basis of degree <= 2, order k = (l, m):
//   (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1) (2,2)
// with Y_00 = 0.282095, Y_1-1 = 0.488603 y, Y_10 = 0.488603 z, Y_11 = 0.488603 x,
// Y_2-2 = 1.092548 xy, Y_2-1 = 1.092548 yz, Y_20 = 0.315392 (3z^2 - 1), Y_21 = 1.092548 xz,
// Y_22 = 0.546274 (x^2 - y^2)  (Ramamoorthi and Hanrahan 2001, "An efficient representation
// for irradiance environment maps").
#include <Eigen/Core>

#include <array>
#include <vector>

namespace host3r::render {

using ShCoefficients = std::array<Eigen::Vector3f, 9>;

// SH basis values Y_k(n) for a unit vector n, in the order above.
std::array<float, 9> sh_basis(const Eigen::Vector3f& n);
// E(n) for the coefficients (per channel).
Eigen::Vector3f eval_sh(const ShCoefficients& sh, const Eigen::Vector3f& n);
// Coefficients of a constant environment: E(n) = rgb for every n.
ShCoefficients sh_constant(const Eigen::Vector3f& rgb);
// Diffuse coefficients from the SH projection of an environment's radiance L(w) (same basis):
// multiplies band l by A_l / pi with A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4.
ShCoefficients sh_irradiance_from_radiance(const ShCoefficients& radiance);

struct Light {
  enum class Kind { kDirectional, kPoint };
  Kind kind = Kind::kDirectional;
  // kDirectional: unit direction from the surface towards the light, world frame.
  // kPoint: light position, world frame, metres.
  Eigen::Vector3f vector = Eigen::Vector3f(0, 0, -1);
  Eigen::Vector3f color = Eigen::Vector3f::Ones();  // radiance scale (point: at 1 m)
};

struct Lighting {
  ShCoefficients sh = sh_constant(Eigen::Vector3f::Constant(1.0f));  // uniform white by default
  std::vector<Light> lights;                                         // at most kMaxLights
  static constexpr int kMaxLights = 8;
};

// Surface appearance of one mesh instance.
struct Material {
  enum class Procedural { kNone, kChecker, kNoise };
  // Albedo when the mesh has neither texture nor vertex colours; otherwise multiplies them.
  Eigen::Vector3f base_color = Eigen::Vector3f::Ones();
  bool use_texture = true;        // use the mesh's texture (when it has one and uvs)
  bool use_vertex_colors = true;  // use the mesh's vertex colours (when it has them)
  float specular = 0.0f;          // k_s
  float shininess = 32.0f;        // Blinn-Phong exponent
  // Procedural 3D texture on mesh-space position, mixed over the albedo: kChecker alternates
  // albedo and albedo2 in cubes of side procedural_scale; kNoise blends them with value noise
  // of that feature size.
  Procedural procedural = Procedural::kNone;
  Eigen::Vector3f albedo2 = Eigen::Vector3f(0.2f, 0.2f, 0.2f);
  float procedural_scale = 0.01f;  // metres
};

// Linear -> sRGB-encoded value in [0, 1] (the renderer's output transfer function).
float linear_to_srgb(float linear);
float srgb_to_linear(float encoded);

}  // namespace host3r::render
