#pragma once
// Neural implicit surface with joint pose refinement, on the project's autograd (nn/autograd).
//
// Model (NeuS: Wang et al., "NeuS: Learning Neural Implicit Surfaces by Volume Rendering for
// Multi-view Reconstruction", NeurIPS 2021; poses refined as in BARF/NeRF--):
//  - coordinates u = (x - c) / h normalise the working box (centre c, half size h) to [-1, 1]^3;
//  - SDF network: positional encoding [u, sin(2^k pi u), cos(2^k pi u)], k < frequencies,
//    `sdf_layers` GELU layers of width `hidden`, output (sdf in units of h, feature);
//  - colour network: [feature, view direction] -> GELU layer of width `color_hidden` -> sigmoid RGB;
//  - volume rendering of NeuS's discrete opacity alpha_i = max(0, (Phi(s f_i) - Phi(s f_i+1)) /
//    Phi(s f_i)), Phi the logistic function, s a learnt sharpness (exp of a parameter),
//    T_i = prod_{j<i} (1 - alpha_j), weights T_i alpha_i; hierarchical sampling: `coarse_samples`
//    stratified samples per ray inside the box, evaluated without gradient, then
//    `fine_samples` drawn from the piecewise-constant pdf of their weights;
//  - loss = |rendered colour - pixel| (foreground pixels) + mask_weight * BCE(opacity, mask)
//    + eikonal_weight * (|grad f| - 1)^2 at random box points and ray samples (forward
//    differences of step `fd_step`, so that no second-order autograd is needed);
//  - every frame's pose gets a correction world_from_cam = T0 * [R(phi) | rho] (applied in the
//    camera frame: rho in metres, phi axis-angle). The network input encoding is a leaf
//    tensor; its gradient is chained by hand through the encoding to the sample points and
//    from there to (phi, rho), which Adam updates (`pose_lr`, `pose_translation_lr`, cosine
//    decay to 10 %) after `pose_warmup` steps.
// Initialisation: the SDF is pretrained to a given field (the TSDF or the visual hull,
// truncated to +- `init_band` of h; unknown samples skipped) with the eikonal term.
// The mesh: the SDF on a `mesh_resolution` grid over the box, marching_cubes.h, small
// components removed, vertex colours from the frames in the refined poses.
// CPU defaults (reduced from NeuS's 512 rays x (64 + 64) samples x 300k steps, 8 x 256 MLP):
// 256 rays x (32 + 16) samples, 600 steps, 3 x 64 MLP, 4 frequencies; about a minute on 2 cores.
#include <functional>
#include <vector>

#include "core/geometry/rigid3.h"
#include "core/geometry/triangle_mesh.h"
#include "recon/frame_ops.h"
#include "recon/marching_cubes.h"
#include "recon/recon_input.h"

namespace host3r::recon {

struct NeuralOptions {
  int iterations = 600;
  int rays = 256;
  int coarse_samples = 32;
  int fine_samples = 16;
  int frequencies = 4;
  int hidden = 64;
  int sdf_layers = 3;
  int feature = 16;
  int color_hidden = 32;
  int pretrain_iterations = 300;
  int pretrain_points = 2048;
  double init_band = 0.1;  // pretraining target truncation, units of the box half size
  double lr = 3e-3;
  double pose_lr = 1e-3;              // rotation corrections, radians per step (Adam)
  double pose_translation_lr = 3e-4;  // translation corrections, units of the box half size
  int pose_warmup = 50;
  // BARF's coarse-to-fine positional encoding: the frequency bands switch on one after another
  // over the first `anneal_iterations` steps (the field is pretrained in the coarsest encoding);
  // 0 = every band from the start.
  int anneal_iterations = 0;
  bool refine_poses = true;
  double mask_weight = 0.3;
  double eikonal_weight = 0.1;
  int eikonal_points = 256;
  double fd_step = 0.01;      // units of the box half size
  double initial_sharpness = 20.0;  // s, per unit of the box half size
  int mesh_resolution = 96;
  double min_component_fraction = 0.05;
  uint64_t seed = 0;
  void check() const;
};

struct NeuralStats {
  std::vector<double> loss;        // total loss per iteration
  std::vector<double> color_loss;  // per iteration
  std::vector<double> pose_step_deg;  // per iteration: mean over frames of the rotation change (0 before pose_warmup)
  double sharpness = 0;            // final s
  double pretrain_loss = 0;
  double seconds_pretrain = 0, seconds_train = 0, seconds_mesh = 0;
};

struct NeuralResult {
  core::TriangleMesh mesh;
  std::vector<core::Rigid3d> world_from_cam;  // refined, one per input frame
  NeuralStats stats;
};

// `init` is the field to pretrain to (metres, negative inside, NaN unknown) and `box` the
// working volume. `progress(iteration, loss)` is called every step when set.
NeuralResult neural_reconstruction(const ReconInput& input, const VoxelGrid& init, const Box3d& box,
                                   const NeuralOptions& options,
                                   const std::function<void(int, double)>& progress = {});

}  // namespace host3r::recon
