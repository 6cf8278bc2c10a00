#include "render/renderer.h"

#include <epoxy/gl.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>

#include "core/util/check.h"
#include "render/gl_objects.h"
#include "render/shaders.h"

namespace host3r::render {

uint16_t RenderedView::label_at(int u, int v) const {
  const size_t i = static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u);
  if (!mask.empty()) return mask[i];
  if (!mask16.empty()) return mask16[i];
  return 0;
}

namespace {

constexpr int kRgbBit = 1, kDepthBit = 2, kMaskBit = 4, kNormalsBit = 8, kPointsBit = 16, kCoverageBit = 32;
constexpr int kGeometryBits = kDepthBit | kMaskBit | kNormalsBit | kPointsBit;
constexpr int kMaxCoverageLabel = 31;
// Targets kept allocated (one per size and output set): callers alternating between output
// sets, like visibility tests followed by full renders, do not reallocate every time.
constexpr size_t kMaxTargets = 4;

struct GpuMesh {
  GlObject vao;
  GlObject positions;
  GlObject normals;
  GlObject uvs;
  GlObject colors;
  GlObject indices;
  GlObject texture;
  std::vector<Eigen::Vector3i> faces;  // kept to recompute normals on update
  core::Aabb3f box;
  size_t num_vertices = 0;
  GLsizei num_indices = 0;
  bool has_uvs = false;
  bool has_colors = false;
  bool has_texture = false;
};

enum Uniform {
  kClipFromCam,
  kCamFromMesh,
  kNormalCamFromMesh,
  kLabel,
  kWorldFromCam,
  kSh,
  kLightVector,
  kLightColor,
  kBaseColor,
  kSpecular,
  kShininess,
  kAlbedo2,
  kProceduralScale,
  kSize,
  kNumUniforms
};
constexpr std::array<const char*, kNumUniforms> kUniformNames = {
    "u_clip_from_cam", "u_cam_from_mesh", "u_normal_cam_from_mesh", "u_label",   "u_world_from_cam",
    "u_sh",            "u_light_vector",  "u_light_color",          "u_base_color",  "u_specular",
    "u_shininess",     "u_albedo2",       "u_procedural_scale",     "u_size"};

struct Program {
  GlObject program;
  std::array<GLint, kNumUniforms> location{};
};

// Framebuffers for one image size and output set.
struct Target {
  int width = 0;
  int height = 0;
  int bits = 0;
  int samples = 1;
  GlObject fbo;                                   // single-sample pass
  std::array<GlObject, shaders::kNumLocations> attachment;
  GlObject depth_buffer;
  GlObject ms_fbo, ms_color, ms_depth;            // colour pass when samples > 1
  GlObject resolve_fbo, resolve_color;
  GlObject coverage_fbo, coverage;                // coverage pass (no depth buffer)
};

struct ReadSpec {
  int bit;
  int location;
  GLenum format;
  GLenum type;
  size_t bytes_per_pixel;
};

// Pixel-buffer set of one view in flight.
struct Slot {
  std::array<GlObject, shaders::kNumLocations> pbo;
  std::array<size_t, shaders::kNumLocations> capacity{};
  GlFence fence;
  bool pending = false;
  size_t view_index = 0;
  RenderedView image;  // reused between views unless the sink moves the images out
  int bits = 0;
};

GLenum attachment_point(int location) { return static_cast<GLenum>(GL_COLOR_ATTACHMENT0 + location); }

Eigen::Matrix4f to_float(const Eigen::Matrix4d& m) { return m.cast<float>(); }

}  // namespace

struct Renderer::Impl {
  RendererOptions options;
  EglContext context;
  std::vector<std::optional<GpuMesh>> meshes;
  std::map<int, Program> mesh_programs;
  std::map<int, Program> background_programs;
  GlObject background_vao;
  GlObject background_texture;
  const core::TextureImage* background_uploaded = nullptr;
  std::vector<uint8_t> background_copy;  // what was uploaded, to detect changes
  std::vector<std::unique_ptr<Target>> targets;  // most recently used last
  Target* target = nullptr;
  std::vector<Slot> slots;

  explicit Impl(const RendererOptions& o) : options(o), context(o.context) {
    if (options.msaa_samples < 1) core::throw_input_error("renderer: msaa_samples {}, expected >= 1", options.msaa_samples);
    if (options.pipeline_depth < 1) core::throw_input_error("renderer: pipeline_depth {}, expected >= 1", options.pipeline_depth);
    if (!(options.min_near > 0)) core::throw_input_error("renderer: min_near {}, expected > 0", options.min_near);
    GLint max_samples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    if (options.msaa_samples > max_samples) {
      core::throw_input_error("renderer: msaa_samples {} exceeds GL_MAX_SAMPLES {} of {}", options.msaa_samples,
                              max_samples, context.renderer());
    }
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glDisable(GL_CULL_FACE);
    glDisable(GL_DITHER);
    background_vao = GlObject(GlKind::kVertexArray);
    slots.resize(static_cast<size_t>(options.pipeline_depth));
    check_gl("renderer set-up");
  }

  GpuMesh& mesh(MeshId id) {
    HOST3R_CHECK_MSG(id >= 0 && static_cast<size_t>(id) < meshes.size() && meshes[static_cast<size_t>(id)],
                     "unknown mesh id {}", id);
    return *meshes[static_cast<size_t>(id)];
  }

  static Program make_program(GlObject program) {
    Program p;
    p.program = std::move(program);
    for (int i = 0; i < kNumUniforms; ++i) p.location[static_cast<size_t>(i)] = glGetUniformLocation(p.program.id(), kUniformNames[static_cast<size_t>(i)]);
    return p;
  }

  Program& mesh_program(const shaders::MeshKey& key) {
    const int packed = key.packed();
    auto it = mesh_programs.find(packed);
    if (it == mesh_programs.end()) {
      it = mesh_programs
               .emplace(packed, make_program(link_program(shaders::mesh_vertex(key), shaders::mesh_fragment(key),
                                                          fmt::format("mesh (variant {})", packed))))
               .first;
    }
    return it->second;
  }

  Program& background_program(int bits) {
    auto it = background_programs.find(bits);
    if (it == background_programs.end()) {
      it = background_programs
               .emplace(bits, make_program(link_program(shaders::background_vertex(), shaders::background_fragment(bits),
                                                        fmt::format("background (outputs {})", bits))))
               .first;
    }
    return it->second;
  }

  void ensure_target(int width, int height, int bits) {
    const int samples = options.msaa_samples;
    for (size_t i = 0; i < targets.size(); ++i) {
      Target& t = *targets[i];
      if (t.width == width && t.height == height && t.bits == bits && t.samples == samples) {
        std::rotate(targets.begin() + static_cast<std::ptrdiff_t>(i), targets.begin() + static_cast<std::ptrdiff_t>(i) + 1, targets.end());
        target = targets.back().get();
        return;
      }
    }
    if (targets.size() >= kMaxTargets) targets.erase(targets.begin());
    targets.push_back(std::make_unique<Target>());
    target = targets.back().get();
    target->width = width;
    target->height = height;
    target->bits = bits;
    target->samples = samples;
    const bool separate_color = samples > 1 && (bits & kRgbBit);
    const int single_bits = (separate_color ? (bits & kGeometryBits) : bits) & ~kCoverageBit;
    static constexpr GLenum kFormats[shaders::kNumLocations] = {GL_RGBA8, GL_R32F, GL_R8UI, GL_RGBA16F, GL_RGBA32F, GL_R32UI};
    if (bits & kCoverageBit) {
      target->coverage_fbo = GlObject(GlKind::kFramebuffer);
      target->coverage = GlObject(GlKind::kRenderbuffer);
      glNamedRenderbufferStorage(target->coverage.id(), GL_R32UI, width, height);
      const GLenum point = attachment_point(shaders::kLocationCoverage);
      glNamedFramebufferRenderbuffer(target->coverage_fbo.id(), point, GL_RENDERBUFFER, target->coverage.id());
      std::array<GLenum, shaders::kNumLocations> draw{};
      draw.fill(GL_NONE);
      draw[shaders::kLocationCoverage] = point;
      glNamedFramebufferDrawBuffers(target->coverage_fbo.id(), shaders::kNumLocations, draw.data());
      const GLenum status = glCheckNamedFramebufferStatus(target->coverage_fbo.id(), GL_FRAMEBUFFER);
      HOST3R_CHECK_MSG(status == GL_FRAMEBUFFER_COMPLETE, "coverage framebuffer incomplete (0x{:x})", status);
    }
    if (single_bits != 0) {
      target->fbo = GlObject(GlKind::kFramebuffer);
      std::array<GLenum, shaders::kNumLocations> draw{};
      for (int loc = 0; loc < shaders::kNumLocations; ++loc) {
        draw[static_cast<size_t>(loc)] = GL_NONE;
        if (!(single_bits & (1 << loc))) continue;
        GLenum format = kFormats[loc];
        if (loc == shaders::kLocationMask && options.label_format == LabelFormat::kU16) format = GL_R16UI;
        GlObject rb(GlKind::kRenderbuffer);
        glNamedRenderbufferStorage(rb.id(), format, width, height);
        glNamedFramebufferRenderbuffer(target->fbo.id(), attachment_point(loc), GL_RENDERBUFFER, rb.id());
        target->attachment[static_cast<size_t>(loc)] = std::move(rb);
        draw[static_cast<size_t>(loc)] = attachment_point(loc);
      }
      target->depth_buffer = GlObject(GlKind::kRenderbuffer);
      glNamedRenderbufferStorage(target->depth_buffer.id(), GL_DEPTH_COMPONENT32F, width, height);
      glNamedFramebufferRenderbuffer(target->fbo.id(), GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, target->depth_buffer.id());
      glNamedFramebufferDrawBuffers(target->fbo.id(), shaders::kNumLocations, draw.data());
      const GLenum status = glCheckNamedFramebufferStatus(target->fbo.id(), GL_FRAMEBUFFER);
      HOST3R_CHECK_MSG(status == GL_FRAMEBUFFER_COMPLETE, "framebuffer incomplete (0x{:x}) for outputs {}", status, single_bits);
    }
    if (separate_color) {
      target->ms_fbo = GlObject(GlKind::kFramebuffer);
      target->ms_color = GlObject(GlKind::kRenderbuffer);
      target->ms_depth = GlObject(GlKind::kRenderbuffer);
      glNamedRenderbufferStorageMultisample(target->ms_color.id(), samples, GL_RGBA8, width, height);
      glNamedRenderbufferStorageMultisample(target->ms_depth.id(), samples, GL_DEPTH_COMPONENT32F, width, height);
      glNamedFramebufferRenderbuffer(target->ms_fbo.id(), GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, target->ms_color.id());
      glNamedFramebufferRenderbuffer(target->ms_fbo.id(), GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, target->ms_depth.id());
      const GLenum draw = GL_COLOR_ATTACHMENT0;
      glNamedFramebufferDrawBuffers(target->ms_fbo.id(), 1, &draw);
      target->resolve_fbo = GlObject(GlKind::kFramebuffer);
      target->resolve_color = GlObject(GlKind::kRenderbuffer);
      glNamedRenderbufferStorage(target->resolve_color.id(), GL_RGBA8, width, height);
      glNamedFramebufferRenderbuffer(target->resolve_fbo.id(), GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, target->resolve_color.id());
      for (GLuint fbo : {target->ms_fbo.id(), target->resolve_fbo.id()}) {
        const GLenum status = glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
        HOST3R_CHECK_MSG(status == GL_FRAMEBUFFER_COMPLETE, "MSAA framebuffer incomplete (0x{:x})", status);
      }
    }
    check_gl("framebuffer allocation");
  }

  std::pair<double, double> near_far(const Scene& scene, const View& view) const {
    if (view.near_far) {
      const auto [n, f] = *view.near_far;
      if (!(n > 0 && f > n)) core::throw_input_error("view near/far {} / {}: expected 0 < near < far", n, f);
      return *view.near_far;
    }
    double z_min = std::numeric_limits<double>::max();
    double z_max = std::numeric_limits<double>::lowest();
    for (const Instance& inst : scene.instances) {
      if (!inst.visible) continue;
      const auto& m = *meshes[static_cast<size_t>(inst.mesh)];
      if (!m.box.valid()) continue;
      const Eigen::Matrix4d cam_from_mesh = view.cam_from_world * inst.world_from_mesh;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1 ? m.box.max : m.box.min).x(), (c & 2 ? m.box.max : m.box.min).y(),
                                     (c & 4 ? m.box.max : m.box.min).z());
        const double z = (cam_from_mesh * corner.homogeneous()).z();
        z_min = std::min(z_min, z);
        z_max = std::max(z_max, z);
      }
    }
    return near_far_from_depth_range(z_min, z_max, options.min_near);
  }

  void upload_background(const core::TextureImage& image) {
    const size_t bytes = static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 3;
    if (background_uploaded == &image && background_copy.size() == bytes &&
        std::memcmp(background_copy.data(), image.rgb.data(), bytes) == 0) {
      return;
    }
    background_texture = GlObject::texture(GL_TEXTURE_2D);
    glTextureStorage2D(background_texture.id(), 1, GL_RGB8, image.width, image.height);
    glTextureSubImage2D(background_texture.id(), 0, 0, 0, image.width, image.height, GL_RGB, GL_UNSIGNED_BYTE, image.rgb.data());
    glTextureParameteri(background_texture.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(background_texture.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(background_texture.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(background_texture.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    background_uploaded = &image;
    background_copy.assign(image.rgb.begin(), image.rgb.begin() + static_cast<std::ptrdiff_t>(bytes));
  }

  void check_scene(const Scene& scene) const {
    for (size_t i = 0; i < scene.instances.size(); ++i) {
      const Instance& inst = scene.instances[i];
      if (inst.mesh < 0 || static_cast<size_t>(inst.mesh) >= meshes.size() || !meshes[static_cast<size_t>(inst.mesh)]) {
        core::throw_input_error("scene instance {}: mesh id {} is not uploaded", i, inst.mesh);
      }
      if (options.label_format == LabelFormat::kU8 && inst.label > 255) {
        core::throw_input_error("scene instance {}: label {} does not fit the uint8 mask (use LabelFormat::kU16)", i, inst.label);
      }
    }
    if (scene.lighting.lights.size() > static_cast<size_t>(Lighting::kMaxLights)) {
      core::throw_input_error("scene lighting: {} lights, at most {} supported", scene.lighting.lights.size(), Lighting::kMaxLights);
    }
    if (scene.background_image != nullptr) {
      const auto& b = *scene.background_image;
      if (b.empty() || b.rgb.size() != static_cast<size_t>(b.width) * static_cast<size_t>(b.height) * 3) {
        core::throw_input_error("scene background image: {}x{} with {} bytes, expected width*height*3", b.width, b.height, b.rgb.size());
      }
    }
  }

  // Draws the scene's instances into the bound framebuffer with the program for `bits`.
  void draw_pass(GLuint fbo, int bits, const Scene& scene, const View& view, const Eigen::Matrix4d& clip_from_cam,
                 const std::function<bool(const Instance&)>& filter) {
    const int w = view.intrinsics.width, h = view.intrinsics.height;
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glViewport(0, 0, w, h);
    const float bg[4] = {scene.background_color.x(), scene.background_color.y(), scene.background_color.z(), 1.0f};
    const float zero[4] = {0, 0, 0, 0};
    const GLuint zero_u[4] = {0, 0, 0, 0};
    for (int loc = 0; loc < shaders::kNumLocations; ++loc) {
      if (!(bits & (1 << loc))) continue;
      if (loc == shaders::kLocationMask || loc == shaders::kLocationCoverage) {
        glClearNamedFramebufferuiv(fbo, GL_COLOR, loc, zero_u);
      } else {
        glClearNamedFramebufferfv(fbo, GL_COLOR, loc, loc == shaders::kLocationRgb ? bg : zero);
      }
    }
    const float far_depth = 0.0f;  // reversed Z
    glClearNamedFramebufferfv(fbo, GL_DEPTH, 0, &far_depth);

    if ((bits & kRgbBit) && scene.background_image != nullptr) {
      upload_background(*scene.background_image);
      Program& bp = background_program(bits);
      glUseProgram(bp.program.id());
      glUniform2f(bp.location[kSize], float(w), float(h));
      glBindTextureUnit(0, background_texture.id());
      glDisable(GL_DEPTH_TEST);
      glDepthMask(GL_FALSE);
      glBindVertexArray(background_vao.id());
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }

    glEnable(GL_DEPTH_TEST);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_GREATER);

    // View-dependent uniform values, uploaded whenever a program is bound.
    const Eigen::Matrix4f clip_f = to_float(clip_from_cam);
    const Eigen::Matrix3f world_from_cam = view.cam_from_world.topLeftCorner<3, 3>().transpose().cast<float>();
    std::array<float, 27> sh{};
    for (size_t k = 0; k < 9; ++k)
      for (int c = 0; c < 3; ++c) sh[k * 3 + static_cast<size_t>(c)] = scene.lighting.sh[k][c];
    const int num_lights = static_cast<int>(scene.lighting.lights.size());
    std::array<float, 4 * Lighting::kMaxLights> light_vectors{};
    std::array<float, 3 * Lighting::kMaxLights> light_colors{};
    for (int i = 0; i < num_lights; ++i) {
      const Light& light = scene.lighting.lights[static_cast<size_t>(i)];
      Eigen::Vector3d v;
      if (light.kind == Light::Kind::kDirectional) {
        v = (view.cam_from_world.topLeftCorner<3, 3>() * light.vector.cast<double>()).normalized();
      } else {
        v = (view.cam_from_world * light.vector.cast<double>().homogeneous()).head<3>();
      }
      for (int c = 0; c < 3; ++c) {
        light_vectors[static_cast<size_t>(4 * i + c)] = float(v[c]);
        light_colors[static_cast<size_t>(3 * i + c)] = light.color[c];
      }
      light_vectors[static_cast<size_t>(4 * i + 3)] = light.kind == Light::Kind::kPoint ? 1.0f : 0.0f;
    }

    // Front to back (by bounding-box centre depth) so early depth tests reject hidden fragments.
    std::vector<std::pair<double, const Instance*>> order;
    for (const Instance& inst : scene.instances) {
      if (!inst.visible || !filter(inst)) continue;
      const GpuMesh& m = mesh(inst.mesh);
      const Eigen::Vector3d c = m.box.valid() ? Eigen::Vector3d(m.box.center().cast<double>()) : Eigen::Vector3d::Zero();
      order.emplace_back((view.cam_from_world * inst.world_from_mesh * c.homogeneous()).z(), &inst);
    }
    std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });

    const Program* bound = nullptr;
    for (const auto& [depth, inst_ptr] : order) {
      const Instance& inst = *inst_ptr;
      GpuMesh& m = mesh(inst.mesh);
      const Material& mat = inst.material;
      shaders::MeshKey key;
      key.output_bits = bits;
      const bool textured = mat.use_texture && m.has_texture;
      if (bits & kRgbBit) {
        key.texture = textured;
        key.vertex_color = mat.use_vertex_colors && m.has_colors;
        key.procedural = static_cast<int>(mat.procedural);
        key.num_lights = num_lights;
        key.specular = mat.specular > 0 && num_lights > 0;
      }
      const Program& p = mesh_program(key);
      const auto& loc = p.location;
      if (&p != bound) {
        bound = &p;
        glUseProgram(p.program.id());
        glUniformMatrix4fv(loc[kClipFromCam], 1, GL_FALSE, clip_f.data());
        if (bits & kRgbBit) {
          glUniformMatrix3fv(loc[kWorldFromCam], 1, GL_FALSE, world_from_cam.data());
          glUniform3fv(loc[kSh], 9, sh.data());
          if (num_lights > 0) {
            glUniform4fv(loc[kLightVector], num_lights, light_vectors.data());
            glUniform3fv(loc[kLightColor], num_lights, light_colors.data());
          }
        }
      }
      const Eigen::Matrix4d cam_from_mesh = view.cam_from_world * inst.world_from_mesh;
      const Eigen::Matrix3d linear = cam_from_mesh.topLeftCorner<3, 3>();
      const Eigen::Matrix3f normal_matrix = linear.inverse().transpose().cast<float>();
      glUniformMatrix4fv(loc[kCamFromMesh], 1, GL_FALSE, to_float(cam_from_mesh).data());
      glUniformMatrix3fv(loc[kNormalCamFromMesh], 1, GL_FALSE, normal_matrix.data());
      glUniform1ui(loc[kLabel], inst.label);
      if (bits & kRgbBit) {
        glUniform3f(loc[kBaseColor], mat.base_color.x(), mat.base_color.y(), mat.base_color.z());
        glUniform1f(loc[kSpecular], mat.specular);
        glUniform1f(loc[kShininess], mat.shininess);
        glUniform3f(loc[kAlbedo2], mat.albedo2.x(), mat.albedo2.y(), mat.albedo2.z());
        glUniform1f(loc[kProceduralScale], std::max(mat.procedural_scale, 1e-6f));
        if (textured) glBindTextureUnit(0, m.texture.id());
      }
      // The y-mirrored window (projection.h) turns outward counter-clockwise faces clockwise;
      // a mirroring pose flips them back.
      glFrontFace(linear.determinant() > 0 ? GL_CW : GL_CCW);
      if (inst.double_sided) {
        glDisable(GL_CULL_FACE);
      } else {
        glEnable(GL_CULL_FACE);
        glCullFace(GL_BACK);
      }
      glBindVertexArray(m.vao.id());
      glDrawElements(GL_TRIANGLES, m.num_indices, GL_UNSIGNED_INT, nullptr);
    }
  }

  // Renders one view into the target (all passes); returns near/far.
  std::pair<double, double> render_to_target(const Scene& scene, const View& view, int bits,
                                             const std::function<bool(const Instance&)>& filter) {
    view.intrinsics.check("view intrinsics");
    const int w = view.intrinsics.width, h = view.intrinsics.height;
    ensure_target(w, h, bits);
    auto [near, far] = near_far(scene, view);
    if (far <= 0) {
      near = options.min_near;  // nothing in front: any valid planes give an empty image
      far = 2 * options.min_near;
    }
    const Eigen::Matrix4d clip = clip_from_camera(view.intrinsics, near, far);
    const bool separate_color = target->samples > 1 && (bits & kRgbBit);
    if (separate_color) {
      draw_pass(target->ms_fbo.id(), kRgbBit, scene, view, clip, filter);
      glBlitNamedFramebuffer(target->ms_fbo.id(), target->resolve_fbo.id(), 0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT,
                             GL_NEAREST);
      if (bits & kGeometryBits) draw_pass(target->fbo.id(), bits & kGeometryBits, scene, view, clip, filter);
    } else if (bits & ~kCoverageBit) {
      draw_pass(target->fbo.id(), bits & ~kCoverageBit, scene, view, clip, filter);
    }
    if (bits & kCoverageBit) {
      // No depth buffer on this framebuffer (every covering fragment lands) and OR of the
      // fragments' label bits: each label's alone mask, all in one pass.
      glEnable(GL_COLOR_LOGIC_OP);
      glLogicOp(GL_OR);
      draw_pass(target->coverage_fbo.id(), kCoverageBit, scene, view, clip, filter);
      glDisable(GL_COLOR_LOGIC_OP);
    }
    return {near, far};
  }

  static ReadSpec read_spec(int loc, LabelFormat label_format) {
    switch (loc) {
      case shaders::kLocationRgb: return {kRgbBit, loc, GL_RGB, GL_UNSIGNED_BYTE, 3};
      case shaders::kLocationDepth: return {kDepthBit, loc, GL_RED, GL_FLOAT, 4};
      case shaders::kLocationMask:
        return label_format == LabelFormat::kU8 ? ReadSpec{kMaskBit, loc, GL_RED_INTEGER, GL_UNSIGNED_BYTE, 1}
                                                : ReadSpec{kMaskBit, loc, GL_RED_INTEGER, GL_UNSIGNED_SHORT, 2};
      case shaders::kLocationNormals: return {kNormalsBit, loc, GL_RGB, GL_FLOAT, 12};
      case shaders::kLocationCoverage: return {kCoverageBit, loc, GL_RED_INTEGER, GL_UNSIGNED_INT, 4};
      default: return {kPointsBit, loc, GL_RGB, GL_FLOAT, 12};
    }
  }

  // Queues asynchronous reads of the target into the slot's pixel buffers.
  void start_readback(Slot& slot, int bits) {
    const int w = target->width, h = target->height;
    const size_t pixels = static_cast<size_t>(w) * static_cast<size_t>(h);
    for (int loc = 0; loc < shaders::kNumLocations; ++loc) {
      if (!(bits & (1 << loc))) continue;
      const ReadSpec spec = read_spec(loc, options.label_format);
      const size_t bytes = pixels * spec.bytes_per_pixel;
      auto& pbo = slot.pbo[static_cast<size_t>(loc)];
      if (!pbo || slot.capacity[static_cast<size_t>(loc)] < bytes) {
        pbo = GlObject(GlKind::kBuffer);
        glNamedBufferData(pbo.id(), static_cast<GLsizeiptr>(bytes), nullptr, GL_STREAM_READ);
        slot.capacity[static_cast<size_t>(loc)] = bytes;
      }
      const bool from_resolve = loc == shaders::kLocationRgb && target->samples > 1;
      const GLuint fbo = from_resolve                           ? target->resolve_fbo.id()
                         : loc == shaders::kLocationCoverage ? target->coverage_fbo.id()
                                                             : target->fbo.id();
      glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
      glNamedFramebufferReadBuffer(fbo, from_resolve ? GL_COLOR_ATTACHMENT0 : attachment_point(loc));
      glBindBuffer(GL_PIXEL_PACK_BUFFER, pbo.id());
      glReadPixels(0, 0, w, h, spec.format, spec.type, nullptr);
    }
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    slot.fence.insert();
    glFlush();
    slot.bits = bits;
    slot.pending = true;
  }

  // Copies the slot's pixel buffers into slot.image (whose vectors keep their capacity).
  RenderedView& finish_readback(Slot& slot) {
    slot.fence.wait();
    RenderedView& out = slot.image;
    for (auto* v : {&out.rgb, &out.mask}) v->clear();
    for (auto* v : {&out.depth, &out.normals, &out.points}) v->clear();
    out.mask16.clear();
    out.coverage.clear();
    const size_t pixels = static_cast<size_t>(out.width) * static_cast<size_t>(out.height);
    for (int loc = 0; loc < shaders::kNumLocations; ++loc) {
      if (!(slot.bits & (1 << loc))) continue;
      const ReadSpec spec = read_spec(loc, options.label_format);
      const size_t bytes = pixels * spec.bytes_per_pixel;
      const GLuint pbo = slot.pbo[static_cast<size_t>(loc)].id();
      const void* data = glMapNamedBufferRange(pbo, 0, static_cast<GLsizeiptr>(bytes), GL_MAP_READ_BIT);
      HOST3R_CHECK_MSG(data != nullptr, "glMapNamedBufferRange of {} bytes failed", bytes);
      auto copy = [&](auto& vec, size_t count) {
        // assign, not resize + memcpy: no zero-fill pass over the image first (the vector was
        // cleared); no reallocation when the capacity is kept from the last view.
        using T = typename std::decay_t<decltype(vec)>::value_type;
        const T* first = static_cast<const T*>(data);
        vec.assign(first, first + count);
      };
      switch (loc) {
        case shaders::kLocationRgb: copy(out.rgb, pixels * 3); break;
        case shaders::kLocationDepth: copy(out.depth, pixels); break;
        case shaders::kLocationMask:
          if (options.label_format == LabelFormat::kU8) copy(out.mask, pixels); else copy(out.mask16, pixels);
          break;
        case shaders::kLocationNormals: copy(out.normals, pixels * 3); break;
        case shaders::kLocationCoverage: copy(out.coverage, pixels); break;
        default: copy(out.points, pixels * 3); break;
      }
      glUnmapNamedBuffer(pbo);
    }
    slot.pending = false;
    return out;
  }

  void render_views(const Scene& scene, std::span<const View> views, int bits,
                    const std::function<bool(const Instance&)>& filter,
                    const std::function<void(size_t, RenderedView&&)>& sink) {
    context.make_current();
    check_scene(scene);
    HOST3R_CHECK_MSG(bits != 0, "no outputs requested");
    if (bits & kCoverageBit) {
      for (size_t i = 0; i < scene.instances.size(); ++i) {
        const uint16_t label = scene.instances[i].label;
        if (label < 1 || label > kMaxCoverageLabel) {
          core::throw_input_error("scene instance {}: label {}, the coverage output needs labels 1..{}", i, label,
                                  kMaxCoverageLabel);
        }
      }
    }
    for (Slot& s : slots) {  // left over by a sink that threw
      if (s.pending) {
        s.fence.wait();
        s.pending = false;
      }
    }
    for (size_t i = 0; i < views.size(); ++i) {
      Slot& slot = slots[i % slots.size()];
      if (slot.pending) sink(slot.view_index, std::move(finish_readback(slot)));
      const auto [near, far] = render_to_target(scene, views[i], bits, filter);
      slot.image.width = views[i].intrinsics.width;
      slot.image.height = views[i].intrinsics.height;
      slot.image.near = near;
      slot.image.far = far;
      slot.view_index = i;
      start_readback(slot, bits);
    }
    // Drain in view order: the oldest pending slot is the one after the last used.
    for (size_t k = 0; k < slots.size(); ++k) {
      Slot& slot = slots[(views.size() + k) % slots.size()];
      if (slot.pending) sink(slot.view_index, std::move(finish_readback(slot)));
    }
    check_gl("render");
  }
};

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>(options)) {}

Renderer::~Renderer() {
  // GL objects are deleted by the members' destructors, which need the context current.
  impl_->context.make_current();
}

const EglContext& Renderer::context() const { return impl_->context; }

MeshId Renderer::add_mesh(const core::TriangleMesh& mesh) {
  impl_->context.make_current();
  const std::string name = mesh.name.empty() ? std::string("<unnamed mesh>") : mesh.name;
  const size_t nv = mesh.vertices.size();
  if (nv == 0 || mesh.faces.empty()) {
    core::throw_input_error("mesh '{}': {} vertices and {} faces, expected a non-empty triangle mesh", name, nv, mesh.faces.size());
  }
  auto check_size = [&](size_t n, const char* what) {
    if (n != 0 && n != nv) core::throw_input_error("mesh '{}': {} {}, expected 0 or {} (one per vertex)", name, n, what, nv);
  };
  check_size(mesh.normals.size(), "normals");
  check_size(mesh.uvs.size(), "uvs");
  check_size(mesh.colors.size(), "colors");
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int idx = mesh.faces[f][k];
      if (idx < 0 || static_cast<size_t>(idx) >= nv) {
        core::throw_input_error("mesh '{}': face {} has vertex index {}, expected 0..{}", name, f, idx, nv - 1);
      }
    }
  }
  for (size_t i = 0; i < nv; ++i) {
    if (!mesh.vertices[i].allFinite()) core::throw_input_error("mesh '{}': vertex {} is not finite", name, i);
  }
  const bool has_texture = !mesh.texture.empty();
  if (has_texture) {
    if (mesh.uvs.empty()) core::throw_input_error("mesh '{}': has a texture but no uvs", name);
    const size_t expected = static_cast<size_t>(mesh.texture.width) * static_cast<size_t>(mesh.texture.height) * 3;
    if (mesh.texture.rgb.size() != expected) {
      core::throw_input_error("mesh '{}': texture {}x{} has {} bytes, expected {}", name, mesh.texture.width,
                              mesh.texture.height, mesh.texture.rgb.size(), expected);
    }
  }

  GpuMesh m;
  m.faces = mesh.faces;
  m.box = core::bounds(mesh);
  m.num_vertices = nv;
  m.num_indices = static_cast<GLsizei>(mesh.faces.size() * 3);
  m.has_uvs = !mesh.uvs.empty();
  m.has_colors = !mesh.colors.empty();
  m.has_texture = has_texture;
  m.vao = GlObject(GlKind::kVertexArray);
  auto attribute = [&](GlObject& buffer, GLuint index, GLint components, const void* data, size_t bytes, GLbitfield flags) {
    buffer = GlObject(GlKind::kBuffer);
    glNamedBufferStorage(buffer.id(), static_cast<GLsizeiptr>(bytes), data, flags);
    glVertexArrayVertexBuffer(m.vao.id(), index, buffer.id(), 0, static_cast<GLsizei>(components * sizeof(float)));
    glVertexArrayAttribFormat(m.vao.id(), index, components, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(m.vao.id(), index, index);
    glEnableVertexArrayAttrib(m.vao.id(), index);
  };
  std::vector<Eigen::Vector3f> normals = mesh.normals;
  if (normals.empty()) {
    core::TriangleMesh tmp;
    tmp.vertices = mesh.vertices;
    tmp.faces = mesh.faces;
    core::compute_vertex_normals(tmp);
    normals = std::move(tmp.normals);
  }
  attribute(m.positions, 0, 3, mesh.vertices.data(), nv * sizeof(Eigen::Vector3f), GL_DYNAMIC_STORAGE_BIT);
  attribute(m.normals, 1, 3, normals.data(), nv * sizeof(Eigen::Vector3f), GL_DYNAMIC_STORAGE_BIT);
  if (m.has_uvs) attribute(m.uvs, 2, 2, mesh.uvs.data(), nv * sizeof(Eigen::Vector2f), 0);
  if (m.has_colors) attribute(m.colors, 3, 3, mesh.colors.data(), nv * sizeof(Eigen::Vector3f), 0);
  m.indices = GlObject(GlKind::kBuffer);
  glNamedBufferStorage(m.indices.id(), static_cast<GLsizeiptr>(mesh.faces.size() * sizeof(Eigen::Vector3i)),
                       mesh.faces.data(), 0);
  glVertexArrayElementBuffer(m.vao.id(), m.indices.id());
  if (has_texture) {
    const int tw = mesh.texture.width, th = mesh.texture.height;
    // TextureImage row 0 is the top (v = 1); GL's first row is t = 0: upload bottom-up.
    std::vector<uint8_t> flipped(mesh.texture.rgb.size());
    const size_t row = static_cast<size_t>(tw) * 3;
    for (int r = 0; r < th; ++r) {
      std::memcpy(flipped.data() + static_cast<size_t>(r) * row,
                  mesh.texture.rgb.data() + static_cast<size_t>(th - 1 - r) * row, row);
    }
    int levels = 1;
    while ((std::max(tw, th) >> levels) > 0) ++levels;
    m.texture = GlObject::texture(GL_TEXTURE_2D);
    glTextureStorage2D(m.texture.id(), levels, GL_SRGB8, tw, th);
    glTextureSubImage2D(m.texture.id(), 0, 0, 0, tw, th, GL_RGB, GL_UNSIGNED_BYTE, flipped.data());
    glGenerateTextureMipmap(m.texture.id());
    glTextureParameteri(m.texture.id(), GL_TEXTURE_MIN_FILTER,
                        impl_->options.texture_filter == TextureFilter::kTrilinear ? GL_LINEAR_MIPMAP_LINEAR
                                                                                   : GL_LINEAR_MIPMAP_NEAREST);
    glTextureParameteri(m.texture.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(m.texture.id(), GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTextureParameteri(m.texture.id(), GL_TEXTURE_WRAP_T, GL_REPEAT);
  }
  check_gl("mesh upload");
  impl_->meshes.push_back(std::move(m));
  return static_cast<MeshId>(impl_->meshes.size() - 1);
}

void Renderer::update_mesh_vertices(MeshId id, std::span<const Eigen::Vector3f> vertices,
                                    std::span<const Eigen::Vector3f> normals) {
  impl_->context.make_current();
  GpuMesh& m = impl_->mesh(id);
  if (vertices.size() != m.num_vertices) {
    core::throw_input_error("update of mesh {}: {} vertices, expected {}", id, vertices.size(), m.num_vertices);
  }
  if (!normals.empty() && normals.size() != m.num_vertices) {
    core::throw_input_error("update of mesh {}: {} normals, expected 0 or {}", id, normals.size(), m.num_vertices);
  }
  core::TriangleMesh tmp;
  tmp.vertices.assign(vertices.begin(), vertices.end());
  m.box = core::bounds(tmp);
  glNamedBufferSubData(m.positions.id(), 0, static_cast<GLsizeiptr>(vertices.size_bytes()), vertices.data());
  if (!normals.empty()) {
    glNamedBufferSubData(m.normals.id(), 0, static_cast<GLsizeiptr>(normals.size_bytes()), normals.data());
  } else {
    tmp.faces = m.faces;
    core::compute_vertex_normals(tmp);
    glNamedBufferSubData(m.normals.id(), 0, static_cast<GLsizeiptr>(tmp.normals.size() * sizeof(Eigen::Vector3f)),
                         tmp.normals.data());
  }
  check_gl("mesh update");
}

void Renderer::remove_mesh(MeshId id) {
  impl_->context.make_current();
  impl_->mesh(id);
  impl_->meshes[static_cast<size_t>(id)].reset();
}

size_t Renderer::num_meshes() const {
  return static_cast<size_t>(std::count_if(impl_->meshes.begin(), impl_->meshes.end(), [](const auto& m) { return m.has_value(); }));
}

RenderedView Renderer::render(const Scene& scene, const View& view, const Outputs& outputs) {
  RenderedView result;
  render_batch(scene, std::span<const View>(&view, 1), outputs, [&](size_t, RenderedView&& r) { result = std::move(r); });
  return result;
}

void Renderer::render_batch(const Scene& scene, std::span<const View> views, const Outputs& outputs,
                            const std::function<void(size_t, RenderedView&&)>& sink) {
  if (!outputs.any()) core::throw_input_error("render: no outputs requested");
  impl_->render_views(scene, views, outputs.bits(), [](const Instance&) { return true; }, sink);
}

std::vector<RenderedView> Renderer::render_batch(const Scene& scene, std::span<const View> views, const Outputs& outputs) {
  std::vector<RenderedView> out(views.size());
  render_batch(scene, views, outputs, [&](size_t i, RenderedView&& r) { out[i] = std::move(r); });
  return out;
}

std::vector<LabelVisibility> label_visibility(const RenderedView& image, std::span<const uint16_t> labels) {
  const size_t pixels = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  HOST3R_CHECK_MSG(image.coverage.size() == pixels && (image.mask.size() == pixels || image.mask16.size() == pixels),
                   "label_visibility needs an image rendered with mask and coverage");
  std::array<int64_t, kMaxCoverageLabel + 1> alone{};
  for (uint32_t bits : image.coverage) {
    for (; bits != 0; bits &= bits - 1) ++alone[static_cast<size_t>(std::countr_zero(bits))];
  }
  std::vector<int64_t> visible(65536, 0);
  if (!image.mask.empty()) {
    for (uint8_t l : image.mask) ++visible[l];
  } else {
    for (uint16_t l : image.mask16) ++visible[l];
  }
  std::vector<LabelVisibility> out;
  for (uint16_t l : labels) {
    HOST3R_CHECK_MSG(l >= 1 && l <= kMaxCoverageLabel, "label_visibility: label {} outside 1..{}", l, kMaxCoverageLabel);
    out.push_back(LabelVisibility{l, visible[l], alone[l]});
  }
  return out;
}

std::vector<LabelVisibility> Renderer::visibility(const Scene& scene, const View& view) {
  std::vector<uint16_t> labels;
  for (const Instance& inst : scene.instances) {
    if (inst.visible) labels.push_back(inst.label);
  }
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  const auto one = std::span<const View>(&view, 1);
  const bool bit_masks = std::all_of(scene.instances.begin(), scene.instances.end(), [](const Instance& i) {
    return i.label >= 1 && i.label <= kMaxCoverageLabel;
  });
  if (bit_masks) {
    std::vector<LabelVisibility> out;
    impl_->render_views(scene, one, kMaskBit | kCoverageBit, [](const Instance&) { return true; },
                        [&](size_t, RenderedView&& r) { out = label_visibility(r, labels); });
    return out;
  }
  std::vector<LabelVisibility> out;
  for (uint16_t l : labels) out.push_back(LabelVisibility{l, 0, 0});
  auto count = [&](const RenderedView& r, uint16_t label) {
    int64_t n = 0;
    for (int v = 0; v < r.height; ++v)
      for (int u = 0; u < r.width; ++u) n += r.label_at(u, v) == label ? 1 : 0;
    return n;
  };
  impl_->render_views(scene, one, kMaskBit, [](const Instance&) { return true; }, [&](size_t, RenderedView&& r) {
    for (auto& lv : out) lv.visible_pixels = count(r, lv.label);
  });
  for (auto& lv : out) {
    const uint16_t label = lv.label;
    impl_->render_views(scene, one, kMaskBit, [label](const Instance& i) { return i.label == label; },
                        [&](size_t, RenderedView&& r) { lv.alone_pixels = count(r, label); });
  }
  return out;
}

std::pair<double, double> Renderer::near_far(const Scene& scene, const View& view) const {
  impl_->check_scene(scene);
  return impl_->near_far(scene, view);
}

}  // namespace host3r::render
