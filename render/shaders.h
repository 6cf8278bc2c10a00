#pragma once
// GLSL 4.50 sources of the renderer's programs. Output locations are fixed (see kLocation*);
// a program is specialised for a set of outputs by the OUT_* defines that prefix the source.
#include <string>

namespace host3r::render::shaders {

inline constexpr int kLocationRgb = 0;
inline constexpr int kLocationDepth = 1;
inline constexpr int kLocationMask = 2;
inline constexpr int kLocationNormals = 3;
inline constexpr int kLocationPoints = 4;
inline constexpr int kLocationCoverage = 5;  // label bit mask, drawn in its own pass (renderer.h)
inline constexpr int kNumLocations = 6;

// Compile-time specialisation of the mesh program. llvmpipe runs every branch of a shader
// under a lane mask, so features a material does not use are compiled out rather than
// skipped with uniforms. Material fields only matter when the rgb output is on.
struct MeshKey {
  int output_bits = 0;  // Outputs::bits() (1 rgb, 2 depth, 4 mask, 8 normals, 16 points, 32 coverage)
  bool texture = false;
  bool vertex_color = false;
  int procedural = 0;   // Material::Procedural as int
  int num_lights = 0;   // 0..8, loop unrolled
  bool specular = false;
  int packed() const;
};

std::string mesh_vertex(const MeshKey& key);
std::string mesh_fragment(const MeshKey& key);
// Full-screen triangle drawing the background image into rgb and clear values elsewhere.
std::string background_vertex();
std::string background_fragment(int output_bits);

}  // namespace host3r::render::shaders
