#include "recon/recon_run.h"

#include <nlohmann/json.hpp>

#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/log.h"
#include "core/util/timer.h"
#include "recon/frame_ops.h"
#include "recon/mesh_export.h"
#include "recon/recon_input.h"

namespace host3r::recon {

using nlohmann::json;

ReconMethod parse_recon_method(const std::string& name) {
  if (name == "vh") return ReconMethod::kVisualHull;
  if (name == "tsdf") return ReconMethod::kTsdf;
  core::throw_input_error("reconstruction method must be vh or tsdf, got '{}'", name);
}

std::string recon_method_name(ReconMethod method) {
  switch (method) {
    case ReconMethod::kVisualHull:
      return "vh";
    case ReconMethod::kTsdf:
      return "tsdf";
  }
  return "?";
}

ReconRunReport run_recon(const ReconRunOptions& options) {
  const core::Timer total;
  core::Timer t;
  json timings, stats, opts;
  ReadInputOptions read;
  read.max_frames = options.max_frames;
  read.read_depth = true;
  const ReconInput input = read_recon_input(options.input, read);
  timings["read"] = t.seconds();
  HOST3R_LOG_INFO("recon: {} frames from {} ({}{})", input.frames.size(), options.input.string(),
                  input.has_masks() ? "masks" : "no masks", input.has_depth() ? ", depth" : ", no depth");
  t.reset();
  core::TriangleMesh mesh;
  switch (options.method) {
    case ReconMethod::kVisualHull: {
      VisualHullOptions o = options.vh;
      o.colorize = false;
      VisualHullStats st;
      mesh = visual_hull(input, o, &st);
      opts = {{"resolution", o.resolution}, {"coarse_resolution", o.coarse_resolution},
              {"min_component_fraction", o.min_component_fraction}, {"bounds", input.has_depth() ? "depth" : "mask cones"}};
      stats = {{"levels", st.levels}, {"evaluated_points", st.evaluated_points}, {"final_points", st.final_points},
               {"voxel", st.voxel}};
      break;
    }
    case ReconMethod::kTsdf: {
      TsdfOptions o = options.tsdf;
      o.colorize = false;
      TsdfStats st;
      mesh = tsdf_fusion(input, o, &st);
      opts = {{"resolution", o.resolution}, {"truncation_voxels", o.truncation_voxels},
              {"free_space_weight", o.free_space_weight}, {"use_confidence", o.use_confidence},
              {"min_component_fraction", o.min_component_fraction}};
      stats = {{"voxel", st.voxel}, {"truncation", st.truncation}, {"observed_voxels", st.observed_voxels},
               {"total_voxels", st.total_voxels}, {"confidence_used", st.confidence_used}};
      break;
    }
  }
  timings["reconstruct"] = t.seconds();
  t.reset();
  colorize_from_frames(mesh, input);
  timings["colorize"] = t.seconds();
  t.reset();
  write_recon_meshes(options.out, mesh);
  timings["write"] = t.seconds();
  timings["total"] = total.seconds();
  json frames = json::array();
  for (const auto& f : input.frames) frames.push_back(f.id);
  opts["max_frames"] = options.max_frames;
  const json root = {{"format", "host3r.recon"},
                     {"input", std::filesystem::absolute(options.input).string()},
                     {"method", recon_method_name(options.method)},
                     {"options", opts},
                     {"frames", frames},
                     {"failed", input.failed},
                     {"mesh", {{"vertices", mesh.vertices.size()}, {"faces", mesh.faces.size()}}},
                     {"stats", stats},
                     {"timings_s", timings},
                     {"peak_rss_bytes", core::peak_rss_bytes()}};
  core::write_file_atomic(options.out / "recon.json", root.dump(2));
  ReconRunReport report;
  report.frames = static_cast<int>(input.frames.size());
  report.seconds = total.seconds();
  report.mesh = std::move(mesh);
  return report;
}

}  // namespace host3r::recon
