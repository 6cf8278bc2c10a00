#pragma once
// Direct photometric refinement of a directed pair's relative pose (`host3r infer
// --photometric on`): view a's own pointmap (order (a, b)) warps view a's hand-object pixels
// into view b, and the pose cam_b_from_cam_a is the one under which the two images agree,
// found by Gauss-Newton on the intensity residuals I_b(pi(K_b T X_a(p))) - I_a(p), coarse to
// fine over an image pyramid, with Huber weights (scale from each iteration's MAD). It is
// keypoint-free, like the network: no features are detected or matched, every textured
// hand-object pixel speaks. It starts from the network's pose and is meant for the close pairs
// a video's graph is made of (infer's default graph: ~80 % of the edges under 15 deg), where
// the network's edge error is about as large as the motion itself.
// What limits it: view a's depth relief. Rotation and relief trade off between two close views
// (the bas-relief ambiguity), so a flattened pointmap makes the refined rotation too large.
// A refinement is kept only when it lowers the robust photometric cost over the same pixels and
// turns the pose by at most max_change_deg; otherwise the network's pose stays (the result says
// why).
#include "core/geometry/camera.h"
#include "core/geometry/pointmap.h"
#include "core/geometry/rigid3.h"

#include <cstdint>
#include <string>
#include <vector>

namespace host3r::infer {

struct PhotometricOptions {
  int levels = 3;                // pyramid levels (each halves the size); coarsest first
  int iterations = 12;           // Gauss-Newton iterations per level at most
  int stride = 1;                // view a's pixels used: every stride-th in x and y (level l: max(stride, 2^l))
  int min_pixels = 200;          // valid residuals needed at the finest level (fewer: the refinement fails;
                                 // a coarser level with fewer is skipped)
  double max_change_deg = 15.0;  // a refinement that turns the pose by more than this is rejected
  double huber_k = 1.345;        // Huber threshold in robust standard deviations (MAD * 1.4826)
  void check() const;
};

// A frame's grey image (luma of RGB, [0, 1]) as a pyramid: level 0 is the frame's size; level
// l+1 averages 2 x 2 pixels of level l (odd sizes drop the last row / column). Each level keeps
// its horizontal and vertical central-difference gradients, and the mask's pyramid (the share
// of in-mask pixels) for the warped side.
struct GreyPyramid {
  struct Level {
    int width = 0, height = 0;
    std::vector<float> grey, gx, gy, mask;  // height * width each
  };
  std::vector<Level> levels;
};
// pixels: height * width * channels uint8, row-major (1 channel: grey; 3 or more: RGB first);
// mask: width * height (non-zero = hand-object) or empty (every pixel in).
GreyPyramid build_grey_pyramid(const uint8_t* pixels, int width, int height, int channels,
                               const std::vector<uint8_t>& mask, int levels);

struct PhotometricResult {
  bool ok = false;                  // refined and accepted
  core::Rigid3d cam_b_from_cam_a;   // the refined pose (ok), else the start
  int pixels = 0;                   // valid residuals at the finest level
  int iterations = 0;               // Gauss-Newton iterations over all levels
  double cost_before = 0.0;         // robust (Huber) cost per pixel at the finest level, start pose
  double cost_after = 0.0;          // the same, refined pose, over the same pixels
  double change_deg = 0.0;          // rotation between the start and the refined pose
  std::string failure;              // why not ok
};

// pts_a: view a's points in camera a (order (a, b)), the size of level 0. Only their depth is
// used: each pixel's point is put back on its own ray, z K_a^-1 (u, v, 1), so that the start's
// warp is the pinhole warp of a depth map (a network's x / z scatters about the ray by pixels,
// and the alignment would fit that scatter). mask_a: view a's pixels to use (non-zero) or
// empty; camera_a, camera_b: the views' intrinsics at level 0; start: the network's
// cam_b_from_cam_a (translation in pts_a's units). Non-finite or non-positive depths are skipped.
PhotometricResult refine_photometric(const GreyPyramid& a, const GreyPyramid& b, const core::Pointmap& pts_a,
                                     const std::vector<uint8_t>& mask_a, const core::PinholeCamera& camera_a,
                                     const core::PinholeCamera& camera_b, const core::Rigid3d& start,
                                     const PhotometricOptions& options = {});

}  // namespace host3r::infer
