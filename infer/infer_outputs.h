#pragma once
// The output folder of `host3r infer` (layout fixed in the coordinator's interfaces; the same
// names as a datagen sequence so `host3r recon` reads either):
//   OUT/rgb/%010d.png, OUT/mask/%010d.png (255/0), OUT/depth/%010d.exr ("Z" in the poses'
//   units, "confidence" >= 1; both 0 where invalid or background), OUT/poses.json
//   (host3r.poses, world_from_cam, world = first posed frame's camera, "focal" per frame,
//   top-level "failed": [ids]), OUT/intrinsics.json (median focal, principal point, K, and
//   "frames": {"<id>": {fx, fy, cx, cy}}), OUT/edges.json (every measured pair: both PnP
//   directions, the kept measurement, drop reason, scale, residuals), OUT/colmap/{cameras,
//   images,points3D}.txt, OUT/points.ply, OUT/scene.glb, OUT/infer.json (written by the caller).
// Frame ids = the numbers of the input files (video: the 0-based frame index).
//
// Point cloud: every posed frame's pixels with depth > 0 and confidence > min_confidence,
// back-projected with the frame's camera and moved to the world; at most max_points of them
// (an even stride over the candidates). Binary little-endian PLY: float x, y, z, uchar red,
// green, blue.
// COLMAP text model (https://colmap.github.io/format.html): PINHOLE cameras (one per frame, or
// one shared when every focal is the same), images with cam_from_world as qw qx qy qz tx ty tz,
// each point3D observed by the one pixel it came from (its track); COLMAP's pixel convention
// puts the centre of the top-left pixel at (0.5, 0.5), so cx, cy and the 2-D points are
// shifted by +0.5 from ours (core/geometry/camera.h: centre at (0, 0)).
// GLB (glTF 2.0 binary): the point cloud (POINTS, COLOR_0 RGBA8 normalised), camera frusta as
// LINES (the first frame's in red), and one glTF perspective camera per posed frame on a node
// whose matrix is world_from_cam with the axes flipped to glTF's camera convention
// (x right, y up, looking down -z): world_from_cam * diag(1, -1, -1, 1).
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/image.h"
#include "core/util/fs.h"
#include "infer/pipeline.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace host3r::infer {

struct ColoredPoints {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<uint8_t, 3>> colors;
  std::vector<std::pair<int, int>> source;  // (frame index, pixel v * W + u)
};

// images: the frames as the network saw them (result.width x result.height, RGB).
ColoredPoints fuse_points(const InferResult& result, const std::vector<core::ImageU8>& images, double min_confidence,
                          int max_points);

void write_point_ply(const core::fs::path& path, const ColoredPoints& cloud);

struct GlbCamera {
  core::Rigid3d world_from_cam;
  core::PinholeCamera camera;
};
// frustum_depth: distance of the frustum's far rectangle from the apex (world units).
void write_scene_glb(const core::fs::path& path, const ColoredPoints& cloud, const std::vector<GlbCamera>& cameras,
                     double frustum_depth);

struct InferOutputOptions {
  double min_confidence = 3.0;  // fused points
  int max_points = 200000;      // points.ply / scene.glb
  int max_colmap_points = 50000;
};

// Writes everything listed above except infer.json. ids: the frame id of each frame index;
// images / masks: preprocessed (masks may be empty).
void write_infer_outputs(const core::fs::path& out, const std::vector<int64_t>& ids,
                         const std::vector<core::ImageU8>& images, const std::vector<core::ImageU8>& masks,
                         const InferResult& result, const InferOutputOptions& options = {});

}  // namespace host3r::infer
