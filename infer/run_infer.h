#pragma once
// `host3r infer` as a library call (cli/cmd_infer.cpp parses the flags into InferCommand):
// frames (folder or video) -> preprocessing -> pointmaps (network, or ground-truth depth with
// --pointmaps-from-depth) -> run_inference (infer/pipeline.h) -> the output folder
// (infer/infer_outputs.h) + OUT/infer.json (resolved options, source, timings per stage in
// seconds, peak RSS, failed frame ids, rotation certificate, edge counts).
//
// Weights: a safetensors file loadable by nn/model/weight_io.h. Its model config comes from
// the metadata key "host3r.model_config" (YAML text of nn::PointmapNetConfig) unless
// model_config names a YAML file (which then wins); nn::read_model_config_metadata reads it.
//
// Ground-truth mode (depth_dir set, weights unused): depth_dir is a datagen sequence folder
// (depth/, intrinsics.json, poses.json) or its depth/ subfolder (the two json files then sit
// in its parent). The frames keep their size (the depth's), pointmaps are computed from depth,
// intrinsics and GT poses (infer/pointmap_source.h DepthPointmaps) and the principal point is
// the GT one; everything else is the network pipeline unchanged.
#include "core/util/fs.h"
#include "infer/pipeline.h"
#include "nn/model/pointmap_config.h"

#include <optional>
#include <string>

namespace host3r::infer {

struct InferCommand {
  core::fs::path frames;        // image folder or video file
  core::fs::path masks;         // optional mask folder
  core::fs::path weights;       // safetensors (network mode)
  core::fs::path model_config;  // optional YAML overriding the metadata
  core::fs::path depth_dir;     // ground-truth mode
  core::fs::path out;
  int num_frames = 60;
  std::string pairs = "all";
  InferOptions options;
};

// Runs the whole command; returns the pipeline result (also written to command.out).
InferResult run_infer_command(const InferCommand& command);

}  // namespace host3r::infer
