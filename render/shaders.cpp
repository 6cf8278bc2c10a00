#include "render/shaders.h"

#include <fmt/format.h>

namespace host3r::render::shaders {
namespace {

std::string header(int bits, const MeshKey* key = nullptr) {
  std::string s = "#version 450 core\n";
  if (key != nullptr && (bits & 1)) {
    if (key->texture) s += "#define USE_TEXTURE\n";
    if (key->vertex_color) s += "#define USE_VERTEX_COLOR\n";
    if (key->procedural != 0) s += fmt::format("#define PROCEDURAL {}\n", key->procedural);
    if (key->specular) s += "#define USE_SPECULAR\n";
    s += fmt::format("#define NUM_LIGHTS {}\n", key->num_lights);
  }
  if (bits & 1) s += "#define OUT_RGB\n";
  if (bits & 2) s += "#define OUT_DEPTH\n";
  if (bits & 4) s += "#define OUT_MASK\n";
  if (bits & 8) s += "#define OUT_NORMALS\n";
  if (bits & 16) s += "#define OUT_POINTS\n";
  if (bits & 32) s += "#define OUT_COVERAGE\n";
  return s;
}

constexpr const char* kOutputs = R"(
#ifdef OUT_RGB
layout(location = 0) out vec4 o_rgb;
#endif
#ifdef OUT_DEPTH
layout(location = 1) out float o_depth;
#endif
#ifdef OUT_MASK
layout(location = 2) out uint o_label;
#endif
#ifdef OUT_NORMALS
layout(location = 3) out vec4 o_normal;
#endif
#ifdef OUT_POINTS
layout(location = 4) out vec4 o_point;
#endif
#ifdef OUT_COVERAGE
layout(location = 5) out uint o_coverage;
#endif
)";

constexpr const char* kMeshVertex = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec3 a_color;
uniform mat4 u_clip_from_cam;
uniform mat4 u_cam_from_mesh;
uniform mat3 u_normal_cam_from_mesh;
out vec3 v_pos_cam;
out vec3 v_normal_cam;
out vec2 v_uv;
out vec3 v_color;
out vec3 v_pos_mesh;
void main() {
  vec4 p = u_cam_from_mesh * vec4(a_position, 1.0);
  v_pos_cam = p.xyz;
  v_normal_cam = u_normal_cam_from_mesh * a_normal;
  v_uv = a_uv;
  v_color = a_color;
  v_pos_mesh = a_position;
  gl_Position = u_clip_from_cam * p;
}
)";

constexpr const char* kMeshFragment = R"(
in vec3 v_pos_cam;
in vec3 v_normal_cam;
in vec2 v_uv;
in vec3 v_color;
in vec3 v_pos_mesh;
uniform uint u_label;
#ifdef OUT_RGB
uniform mat3 u_world_from_cam;
uniform vec3 u_sh[9];
#if NUM_LIGHTS > 0
uniform vec4 u_light_vector[NUM_LIGHTS];  // camera frame; w = 0 direction to light, w = 1 position
uniform vec3 u_light_color[NUM_LIGHTS];
#endif
uniform vec3 u_base_color;
#ifdef USE_SPECULAR
uniform float u_specular;
uniform float u_shininess;
#endif
#ifdef PROCEDURAL
uniform vec3 u_albedo2;
uniform float u_procedural_scale;
#endif
#ifdef USE_TEXTURE
layout(binding = 0) uniform sampler2D u_texture;
#endif

#if defined(PROCEDURAL) && PROCEDURAL == 2
float hash3(vec3 p) {
  p = fract(p * 0.3183099 + vec3(0.1, 0.2, 0.3));
  p *= 17.0;
  return fract(p.x * p.y * p.z * (p.x + p.y + p.z));
}
float value_noise(vec3 x) {
  vec3 i = floor(x);
  vec3 f = fract(x);
  f = f * f * (3.0 - 2.0 * f);
  return mix(mix(mix(hash3(i), hash3(i + vec3(1, 0, 0)), f.x),
                 mix(hash3(i + vec3(0, 1, 0)), hash3(i + vec3(1, 1, 0)), f.x), f.y),
             mix(mix(hash3(i + vec3(0, 0, 1)), hash3(i + vec3(1, 0, 1)), f.x),
                 mix(hash3(i + vec3(0, 1, 1)), hash3(i + vec3(1, 1, 1)), f.x), f.y), f.z);
}
#endif
vec3 eval_sh(vec3 n) {
  return u_sh[0] * 0.282095
       + u_sh[1] * (0.488603 * n.y) + u_sh[2] * (0.488603 * n.z) + u_sh[3] * (0.488603 * n.x)
       + u_sh[4] * (1.092548 * n.x * n.y) + u_sh[5] * (1.092548 * n.y * n.z)
       + u_sh[6] * (0.315392 * (3.0 * n.z * n.z - 1.0)) + u_sh[7] * (1.092548 * n.x * n.z)
       + u_sh[8] * (0.546274 * (n.x * n.x - n.y * n.y));
}
vec3 linear_to_srgb(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}
#endif
void main() {
#if defined(OUT_RGB) || defined(OUT_NORMALS)
  vec3 n = normalize(v_normal_cam);
  if (!gl_FrontFacing) n = -n;
#endif
#ifdef OUT_RGB
  vec3 albedo = u_base_color;
#ifdef USE_TEXTURE
  albedo *= texture(u_texture, v_uv).rgb;
#endif
#ifdef USE_VERTEX_COLOR
  albedo *= v_color;
#endif
#if defined(PROCEDURAL) && PROCEDURAL == 1
  vec3 cell = floor(v_pos_mesh / u_procedural_scale);
  albedo = mod(cell.x + cell.y + cell.z, 2.0) >= 1.0 ? u_albedo2 : albedo;
#elif defined(PROCEDURAL) && PROCEDURAL == 2
  albedo = mix(albedo, u_albedo2, value_noise(v_pos_mesh / u_procedural_scale));
#endif
  vec3 diffuse = max(eval_sh(u_world_from_cam * n), vec3(0.0));
  vec3 color = vec3(0.0);
#if NUM_LIGHTS > 0
  vec3 specular = vec3(0.0);
  vec3 view = -normalize(v_pos_cam);
  for (int i = 0; i < NUM_LIGHTS; ++i) {
    vec3 l = u_light_vector[i].xyz;
    vec3 c = u_light_color[i];
    // Branch-free point/directional select: w = 1 for point lights.
    vec3 to_light = l - u_light_vector[i].w * v_pos_cam;
    float d2 = max(dot(to_light, to_light), 1e-12);
    l = to_light * inversesqrt(d2);
    c /= mix(1.0, d2, u_light_vector[i].w);
    float ndl = max(dot(n, l), 0.0);
    diffuse += c * ndl;
#ifdef USE_SPECULAR
    vec3 h = normalize(l + view);
    specular += c * (ndl > 0.0 ? pow(max(dot(n, h), 0.0), u_shininess) : 0.0);
#endif
  }
#ifdef USE_SPECULAR
  color += u_specular * specular;
#endif
#endif
  o_rgb = vec4(linear_to_srgb(albedo * diffuse + color), 1.0);
#endif
#ifdef OUT_DEPTH
  o_depth = v_pos_cam.z;
#endif
#ifdef OUT_MASK
  o_label = u_label;
#endif
#ifdef OUT_NORMALS
  o_normal = vec4(n, 0.0);
#endif
#ifdef OUT_POINTS
  o_point = vec4(v_pos_cam, 1.0);
#endif
#ifdef OUT_COVERAGE
  o_coverage = 1u << u_label;  // OR-ed into the target by the logic op
#endif
}
)";

constexpr const char* kBackgroundVertex = R"(#version 450 core
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

constexpr const char* kBackgroundFragment = R"(
uniform vec2 u_size;
layout(binding = 0) uniform sampler2D u_background;
void main() {
#ifdef OUT_RGB
  o_rgb = vec4(texture(u_background, gl_FragCoord.xy / u_size).rgb, 1.0);
#endif
#ifdef OUT_DEPTH
  o_depth = 0.0;
#endif
#ifdef OUT_MASK
  o_label = 0u;
#endif
#ifdef OUT_NORMALS
  o_normal = vec4(0.0);
#endif
#ifdef OUT_POINTS
  o_point = vec4(0.0);
#endif
#ifdef OUT_COVERAGE
  o_coverage = 0u;
#endif
}
)";

}  // namespace

int MeshKey::packed() const {
  if (!(output_bits & 1)) return output_bits;
  return output_bits | (texture ? 1 << 6 : 0) | (vertex_color ? 1 << 7 : 0) | (procedural << 8) | (num_lights << 10) |
         (specular ? 1 << 14 : 0);
}

std::string mesh_vertex(const MeshKey& key) { return header(key.output_bits, &key) + kMeshVertex; }
std::string mesh_fragment(const MeshKey& key) { return header(key.output_bits, &key) + kOutputs + kMeshFragment; }
std::string background_vertex() { return kBackgroundVertex; }
std::string background_fragment(int bits) { return header(bits) + kOutputs + kBackgroundFragment; }

}  // namespace host3r::render::shaders
