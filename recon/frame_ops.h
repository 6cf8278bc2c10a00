#pragma once
// Per-frame helpers shared by the reconstruction methods: 2-D signed distance of the masks,
// a CPU depth buffer of a mesh, vertex colours from the frames, and the working volume.
#include <Eigen/Core>

#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "recon/recon_input.h"

namespace host3r::recon {

// Exact Euclidean signed distance (pixels) of a width x height mask (1 = foreground):
// positive outside, negative inside, the zero level half a pixel from the foreground pixel
// centres (Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions", 2012).
std::vector<float> signed_distance_2d(const std::vector<uint8_t>& mask, int width, int height);

// Bilinear sample of a row-major width x height plane at pixel (u, v) (pixel centres at
// integers), the coordinates clamped to the image.
float sample_bilinear(const std::vector<float>& plane, int width, int height, double u, double v);

// Depth (z in the camera frame) of the nearest triangle per pixel, +inf where none: a
// scan-converting z-buffer with perspective-correct depth, pixel centres at integers.
std::vector<float> render_depth(const core::TriangleMesh& mesh, const core::PinholeCamera& camera,
                                const core::Rigid3d& cam_from_world);

// Vertex colours (the frames' pixel values / 255) averaged over the frames that see each vertex
// (depth-tested against render_depth of the mesh, inside the mask when there is one), weighted
// by the cosine between the normal and the viewing ray. Unseen vertices get mid grey.
// Needs mesh normals (computed when missing).
void colorize_from_frames(core::TriangleMesh& mesh, const ReconInput& input);

// An axis-aligned working box in the world frame.
struct Box3d {
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  Eigen::Vector3d extent() const { return max - min; }
  Eigen::Vector3d center() const { return 0.5 * (min + max); }
};

// Box of the back-projected valid depth pixels (inside the mask when there is one), per axis
// the 0.5% .. 99.5% quantiles, enlarged by `pad_fraction` of the extent on each side.
// Throws InputError when no frame has valid depth.
Box3d depth_bounds(const ReconInput& input, double pad_fraction);

// Box around the intersection of the masks' viewing cones: the least-squares meeting point of
// the rays through each mask's centroid, with a half width of 1.5 x the largest angular radius
// of a mask's bounding box times that frame's distance. Throws InputError when a mask is empty.
Box3d cone_bounds(const ReconInput& input);

}  // namespace host3r::recon
