#pragma once
// One reconstruction-evaluation run over one or more sequences, the library function behind
// `host3r eval recon` (and the mesh half of `host3r eval run`). Meshes are read with
// core::load_mesh (any format assimp reads). Inputs per sequence:
//  - the GT mesh (metres; for a SHOWMe root, gt_mesh/ho/homesh.obj with the mm -> m rule);
//  - the predicted mesh, or none (the method produced no mesh: counts against the rate);
//  - the similarity bringing the prediction into the GT frame: the est_to_gt found by the pose
//    evaluation of the same sequence (from a results.json of `host3r eval poses`, or computed in
//    the same run); without one the prediction is taken to be in the GT frame (a note says so).
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/sim3.h"
#include "eval/recon_metrics.h"
#include "eval/report.h"

namespace host3r::eval {

struct ReconSequenceInput {
  std::string name;
  std::filesystem::path gt_mesh;
  bool gt_showme_units = false;  // apply showme_rescale_mesh() to the GT mesh
  std::optional<std::filesystem::path> pred_mesh;
};

// Reads the per-sequence "est_to_gt_similarity" of a results.json written by `host3r eval
// poses`, by sequence name. Throws InputError naming the file and key when malformed.
std::map<std::string, core::Sim3d> read_pose_similarities(const std::filesystem::path& results_json);

// The first existing <dir>/<name>.{ply,obj,glb,off,stl} or <dir>/<name>/mesh.{ply,obj}; nullopt if none.
std::optional<std::filesystem::path> find_sequence_mesh(const std::filesystem::path& dir, const std::string& name);

// Evaluates every sequence into report.recons (and sets report.recon_options).
void run_recon_evaluation(const std::vector<ReconSequenceInput>& inputs, const ReconEvalOptions& options,
                          const std::map<std::string, core::Sim3d>& pred_to_gt, EvalReport& report);

}  // namespace host3r::eval
