#pragma once
// Procedural graspable objects: the out-of-the-box substitute for ShapeNet's graspable
// classes. Every mesh is closed and consistently oriented (outward normals, counter-
// clockwise outside) once coincident vertices are welded - UV seams duplicate vertices - and
// some categories are unions of overlapping closed parts (mug = body + handle, knife =
// handle + blade). Meshes are centred on their bounding-box centre, in metres, with UVs,
// vertex normals and a procedural RGB texture.
//
// Builders: surfaces of revolution (bottle, mug body, can, jar, bowl), superquadrics on a
// cube-sphere grid (box, remote, ball, knife handle), extrusions of convex outlines (phone,
// knife blade) and a swept tube (mug handle).
#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "core/geometry/triangle_mesh.h"
#include "core/util/rng.h"

namespace host3r::datagen {

enum class ObjectCategory { kBottle, kMug, kCan, kJar, kBowl, kBox, kPhone, kRemote, kKnife, kBall };
inline constexpr int kNumObjectCategories = 10;
inline constexpr std::array<std::string_view, kNumObjectCategories> kObjectCategoryNames = {
    "bottle", "mug", "can", "jar", "bowl", "box", "phone", "remote", "knife", "ball"};
static_assert(kObjectCategoryNames.size() == static_cast<size_t>(ObjectCategory::kBall) + 1);

std::string_view category_name(ObjectCategory category);
// Throws InputError listing the valid names.
ObjectCategory parse_category(std::string_view name);

// Procedural textures (RGB8, square). kProduct is printed packaging: a plastic, paper or wood
// substrate under a label band of panels with a logo, title and body text in a random glyph
// set, a barcode, a ruled table or a badge - different on every side, with corners at several
// scales (for feature-based peers on renders at real-video resolution).
enum class TextureStyle { kSolid, kStripes, kChecker, kNoise, kLabel, kProduct };
// Throws InputError listing the valid names (solid, stripes, checker, noise, label, product).
TextureStyle parse_texture_style(std::string_view name);

struct ObjectOptions {
  // The largest bounding-box side of every object lies in [min_size, max_size] (metres),
  // intersected with the category's natural range (e.g. a ball 4-12 cm, a bottle 15-25 cm).
  double min_size = 0.03;
  double max_size = 0.25;
  int radial_segments = 48;   // around surfaces of revolution
  int grid = 16;              // cube-sphere cells per face side (superquadrics)
  int texture_size = 256;     // square texture side (pixels)
  // Every object's texture in this style instead of its category's own (kProduct: printed
  // packaging, as real products look; see make_texture). Geometry is drawn first, so an
  // object keeps its shape and size whatever the style.
  std::optional<TextureStyle> texture_style;
};

// Deterministic in the generator state.
core::TriangleMesh make_object(ObjectCategory category, core::Rng& rng, const ObjectOptions& options = {});
// A category drawn uniformly, then make_object.
core::TriangleMesh make_random_object(core::Rng& rng, const ObjectOptions& options = {});

// Procedural texture of a style (RGB8, square).
core::TextureImage make_texture(TextureStyle style, core::Rng& rng, int size);

}  // namespace host3r::datagen
