#pragma once
// Reconstruction evaluation, the SHOWMe protocol (../shared/spec/evaluation.md,
// "Reconstruction evaluation"), as the public script evaluation/eval_recon.py computes it:
//  1. the predicted mesh is mapped into the GT frame by `pred_to_gt` (the similarity found by
//     the pose evaluation; predictions are up to scale), then, if `icp`, by point-to-point ICP
//     of its vertices onto the GT vertices (max correspondence 0.1 m, from identity; icp.h);
//  2. both meshes are moved into the frame of the GT mesh's oriented bounding box
//     (oriented_box.h: trimesh's minimum-volume box), whose centre is the origin;
//  3. predicted vertices are kept when strictly inside the GT box scaled by 1.05 about its
//     centre (min * 1.05 < v < max * 1.05 per axis); faces with a removed vertex are dropped;
//  4. 100,000 points are sampled on each surface (mesh_sampling.h);
//  5. accuracy (cm)       = mean over predicted points of the distance to the nearest GT point
//     completion (cm)     = mean over GT points of the distance to the nearest predicted point
//     completion ratio(%) = GT points with that distance < 5 mm
//     precision (%)       = predicted points with distance to GT < 5 mm
//     F-score@5mm (%)     = 2 P R / (P + R) (0 when P + R = 0; the script divides by zero)
//     normal consistency  = on a second, independent sample of each surface with face normals:
//       normal accuracy = mean over predicted points of |n_pred . n_gt(nearest GT point)|,
//       normal completion = mean over GT points of |n_gt . n_pred(nearest)|, and their mean (%).
// Across sequences: reconstruction rate = % of sequences with a mesh; the other values are
// means over sequences with a mesh.
// The public script stores the precision under the key 'completion_rec' (and the normal
// completion under 'normal_acc'); our output uses the names above and says so in its notes.
#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "eval/icp.h"
#include "eval/oriented_box.h"
#include "core/geometry/sim3.h"

namespace host3r::eval {

struct ReconEvalOptions {
  std::optional<core::Sim3d> pred_to_gt;  // applied first (e.g. SequencePoseResult::est_to_gt)
  bool icp = false;                        // the public script's default (align=False)
  IcpOptions icp_options;
  double crop_scale = 1.05;
  int64_t num_samples = 100000;
  double threshold_m = 0.005;
  bool normal_consistency = true;
  uint64_t seed = 0;
  // Points kept (with their distances, m) for the report's error plots, per surface.
  int64_t num_plot_points = 3000;
  // Faces kept (every k-th beyond this) in the error meshes for the report's mesh renders.
  int64_t num_plot_faces = 8000;
  void check() const;
};

// A mesh in the GT box frame with, per vertex, the distance (m) to the other surface's samples
// (the same nearest-neighbour structure the metrics use); for the report's renders.
struct ErrorMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;  // a subset (every k-th) when the mesh had more than num_plot_faces
  std::vector<double> vertex_dist_m;
  int64_t faces_total = 0;
};

struct ReconResult {
  std::string name;
  bool has_mesh = true;
  // NaN when a surface has no samples (e.g. nothing left after the crop).
  double accuracy_cm = 0;
  double completion_cm = 0;
  double completion_ratio_percent = 0;
  double precision_percent = 0;
  double fscore_percent = 0;
  double normal_accuracy_percent = 0;
  double normal_completion_percent = 0;
  double normal_consistency_percent = 0;
  bool icp_applied = false;
  IcpResult icp;
  OrientedBox gt_box;
  int64_t pred_faces = 0;
  int64_t pred_faces_after_crop = 0;
  int64_t pred_samples = 0;
  int64_t gt_samples = 0;
  // Subsets of the samples, in the GT box frame, with their nearest-neighbour distances (m).
  std::vector<Eigen::Vector3d> plot_pred_points, plot_gt_points;
  std::vector<double> plot_pred_dist_m, plot_gt_dist_m;
  ErrorMesh plot_pred_mesh;  // the cropped prediction, distances to GT
  ErrorMesh plot_gt_mesh;    // the GT mesh, distances to the prediction (empty when nothing is left)
  std::vector<std::string> deviations;
  std::vector<std::string> notes;
};

ReconResult evaluate_reconstruction(const core::TriangleMesh& pred, const core::TriangleMesh& gt,
                                    const ReconEvalOptions& options = {}, std::string name = {});

// The note on the public script's key names, as it appears in reports.
std::string public_script_key_note();

// A sequence for which the method produced no mesh (counts against the reconstruction rate).
ReconResult missing_reconstruction(std::string name);

struct AggregateReconResult {
  int64_t num_sequences = 0;
  int64_t num_with_mesh = 0;
  double reconstruction_rate_percent = 0;
  // Means over sequences with a mesh (and, per value, where it is defined).
  double accuracy_cm = 0, completion_cm = 0, completion_ratio_percent = 0, precision_percent = 0,
         fscore_percent = 0, normal_consistency_percent = 0;
  std::vector<std::string> deviations;
};

AggregateReconResult aggregate_reconstructions(const std::vector<ReconResult>& sequences);

}  // namespace host3r::eval
