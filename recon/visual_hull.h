#pragma once
// Visual hull (Laurentini, "The Visual Hull Concept for Silhouette-Based Image Understanding",
// PAMI 1994) of the masks in the given poses, as an implicit surface:
//   f(x) = max over frames of  sd_i(project_i(x)) * z_i(x) / fx_i
// where sd_i is the mask's 2-D signed distance (pixels, frame_ops.h), z_i the depth of x in
// camera i: the largest (approximately metric) distance of x outside one of the silhouette
// cones; f < 0 exactly where x projects inside every mask. Points behind a camera or outside
// its image count as outside that silhouette (the object must be seen whole in every frame).
// Coarse to fine: the first level covers the working box (the depth's box when depth is given,
// else the masks' cone intersection, frame_ops.h) with `coarse_resolution` cells on its longest
// side; the box then shrinks to the carved region (+ 2 cells), and each finer level (half the
// spacing, up to `resolution` cells on the longest side of the shrunk box) evaluates f only
// where the interpolated coarser f is within 2 coarse cell diagonals of 0; elsewhere the sign
// is certain and the interpolated value is kept. The mesh is the zero level (marching_cubes.h),
// small components removed, coloured from the frames.
#include "core/geometry/triangle_mesh.h"
#include "recon/marching_cubes.h"
#include "recon/recon_input.h"

namespace host3r::recon {

struct VisualHullOptions {
  int resolution = 160;        // cells along the longest side of the carved box (final level)
  int coarse_resolution = 24;  // cells along the longest side of the first level
  double min_component_fraction = 0.05;  // drop components smaller than this x the largest
  bool colorize = true;
  void check() const;
};

struct VisualHullStats {
  int levels = 0;
  int64_t evaluated_points = 0;  // f evaluations (points x all frames counted once per point)
  int64_t final_points = 0;      // samples of the final grid
  double voxel = 0;              // final spacing
};

// The carved implicit field on the final grid (needs masks; throws InputError otherwise).
VoxelGrid visual_hull_field(const ReconInput& input, const VisualHullOptions& options, VisualHullStats* stats = nullptr);

core::TriangleMesh visual_hull(const ReconInput& input, const VisualHullOptions& options,
                               VisualHullStats* stats = nullptr);

}  // namespace host3r::recon
