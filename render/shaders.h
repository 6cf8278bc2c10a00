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
inline constexpr int kNumLocations = 5;

// `output_bits` uses Outputs::bits() (1 rgb, 2 depth, 4 mask, 8 normals, 16 points).
std::string mesh_vertex(int output_bits);
std::string mesh_fragment(int output_bits);
// Full-screen triangle drawing the background image into rgb and clear values elsewhere.
std::string background_vertex();
std::string background_fragment(int output_bits);

}  // namespace host3r::render::shaders
