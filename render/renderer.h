#pragma once
// Off-screen rasteriser for ground-truth views: RGB, metric depth, label masks, camera-frame
// normals and pointmaps at any OpenCV intrinsics (see projection.h for the exact pixel mapping).
//
// Use: construct one Renderer (it owns an EGL context), upload each mesh once with add_mesh()
// (vertex positions may be replaced later with update_mesh_vertices(), e.g. for a posed hand),
// then describe a Scene (mesh instances with pose, label and material, lighting, background)
// and render any number of Views (intrinsics + cam_from_world). render_batch() pipelines the
// readback through pixel buffer objects so that the GPU renders view i+1 while view i is copied.
//
// Outputs (all HxW, row 0 = top image row, row-major, pixel (u, v) at index v * width + u):
//   rgb     uint8 x3, sRGB-encoded shading (optionally multisample anti-aliased);
//   depth   float32 metres along the optical axis (camera-frame Z), 0 where no surface; written
//           by the fragment shader from the perspective-correct interpolated camera-frame
//           position at the pixel centre, never from the depth buffer, never blended;
//   mask    label of the visible instance (0 = background), uint8, or uint16 in mask16 when
//           RendererOptions::label_format is kU16;
//   normals float32 x3, unit camera-frame normal of the visible surface, facing the camera
//           (interpolated vertex normals), 0 where no surface;
//   points  float32 x3, camera-frame XYZ of the visible surface (= unproject(u, v, depth)), 0
//           where no surface;
//   coverage uint32, bit l set where any instance of label l covers the pixel, occluded or not
//           (labels 1..31 only): the "label rendered alone" masks of every label at once, drawn
//           in one extra pass without depth test; with mask, label_visibility() gives the
//           occlusion of every label from one render.
// Depth, mask, normals and points come from a single-sample pass, so they never mix two
// surfaces. Threading: a Renderer must be used from one thread at a time.
#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "render/egl_context.h"
#include "render/lighting.h"
#include "render/projection.h"

namespace host3r::render {

enum class LabelFormat { kU8, kU16 };
// Minification filter of mesh textures: kMipmapBilinear (GL_LINEAR_MIPMAP_NEAREST) is ~10%
// faster on llvmpipe than kTrilinear (GL_LINEAR_MIPMAP_LINEAR), at the cost of visible
// mip-level seams on receding surfaces.
enum class TextureFilter { kMipmapBilinear, kTrilinear };

struct RendererOptions {
  ContextOptions context;
  LabelFormat label_format = LabelFormat::kU8;
  TextureFilter texture_filter = TextureFilter::kMipmapBilinear;
  // Samples for the colour output (1 = no anti-aliasing). Depth/labels/normals/points always
  // come from a separate single-sample pass when > 1.
  int msaa_samples = 1;
  // Smallest near plane (metres) used when the scene reaches behind the camera.
  double min_near = 1e-3;
  // Views kept in flight by render_batch (pixel-buffer sets); >= 1.
  int pipeline_depth = 2;
};

// Which images to produce. Fewer outputs render faster (the shader is specialised per set).
struct Outputs {
  bool rgb = true;
  bool depth = true;
  bool mask = true;
  bool normals = false;
  bool points = false;
  bool coverage = false;
  bool any() const { return rgb || depth || mask || normals || points || coverage; }
  int bits() const {
    return (rgb ? 1 : 0) | (depth ? 2 : 0) | (mask ? 4 : 0) | (normals ? 8 : 0) | (points ? 16 : 0) | (coverage ? 32 : 0);
  }
};

using MeshId = int;

struct Instance {
  MeshId mesh = -1;
  Eigen::Matrix4d world_from_mesh = Eigen::Matrix4d::Identity();
  uint16_t label = 1;  // 0 is background; use >= 1
  Material material;
  bool visible = true;
  // false: back faces are culled, which is faster (no hidden-side shading) and correct only
  // for closed meshes with consistent outward winding (counter-clockwise seen from outside).
  bool double_sided = true;
};

struct Scene {
  std::vector<Instance> instances;
  Lighting lighting;
  Eigen::Vector3f background_color = Eigen::Vector3f::Zero();  // sRGB-encoded in [0, 1]
  // Optional background image (RGB8, row 0 top, any size: stretched to the view). Not owned;
  // must outlive the render call.
  const core::TextureImage* background_image = nullptr;
};

struct View {
  Intrinsics intrinsics;  // core::PinholeCamera
  Eigen::Matrix4d cam_from_world = Eigen::Matrix4d::Identity();
  // Optional explicit clip planes (metres); by default chosen from the scene's bounds.
  std::optional<std::pair<double, double>> near_far;
};

struct RenderedView {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;      // H*W*3
  std::vector<float> depth;      // H*W
  std::vector<uint8_t> mask;     // H*W (LabelFormat::kU8)
  std::vector<uint16_t> mask16;  // H*W (LabelFormat::kU16)
  std::vector<float> normals;    // H*W*3
  std::vector<float> points;     // H*W*3
  std::vector<uint32_t> coverage;  // H*W label bit masks
  double near = 0;               // clip planes used
  double far = 0;
  // Label at pixel (u, v) whatever the label format (0 when no mask was rendered).
  uint16_t label_at(int u, int v) const;
};

// Pixel counts per label in one view: in the full scene, and with only that label's instances
// drawn. occlusion() = 1 - visible / alone (0 when alone is 0).
struct LabelVisibility {
  uint16_t label = 0;
  int64_t visible_pixels = 0;
  int64_t alone_pixels = 0;
  double occlusion() const { return alone_pixels > 0 ? 1.0 - double(visible_pixels) / double(alone_pixels) : 0.0; }
  bool operator==(const LabelVisibility&) const = default;
};

// Visibility of `labels` (each in 1..31) from one image rendered with mask and coverage:
// visible = pixels whose mask is the label, alone = pixels whose coverage has its bit. Equal to
// Renderer::visibility() of the same scene and view.
std::vector<LabelVisibility> label_visibility(const RenderedView& image, std::span<const uint16_t> labels);

class Renderer {
 public:
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const EglContext& context() const;

  // Uploads vertices, faces, normals (computed when absent), uvs, colours and texture.
  // Throws core::InputError naming mesh.name if it is empty or inconsistent (an attribute
  // array of the wrong length, a face index out of range, a texture without uvs).
  MeshId add_mesh(const core::TriangleMesh& mesh);
  // Replaces vertex positions (and normals; recomputed from the faces when normals is empty).
  // Sizes must match the uploaded mesh.
  void update_mesh_vertices(MeshId id, std::span<const Eigen::Vector3f> vertices,
                            std::span<const Eigen::Vector3f> normals = {});
  void remove_mesh(MeshId id);
  size_t num_meshes() const;

  RenderedView render(const Scene& scene, const View& view, const Outputs& outputs = {});
  // Renders every view of the scene; sink(i, image) receives them in order. Readback of view i
  // overlaps with rendering of view i + 1 (pipeline_depth views in flight). The sink may move
  // the image (or some of its vectors) out; whatever it leaves is reused for a later view, so
  // a sink that only reads the images avoids all per-view allocation.
  void render_batch(const Scene& scene, std::span<const View> views, const Outputs& outputs,
                    const std::function<void(size_t, RenderedView&&)>& sink);
  std::vector<RenderedView> render_batch(const Scene& scene, std::span<const View> views,
                                         const Outputs& outputs = {});

  // Visibility of each label present among the scene's visible instances (sorted by label).
  // Labels 1..31: one render with mask + coverage; otherwise one mask render per label more.
  std::vector<LabelVisibility> visibility(const Scene& scene, const View& view);

  // Near/far the renderer would use for this view (from the bounds of the visible instances).
  std::pair<double, double> near_far(const Scene& scene, const View& view) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace host3r::render
