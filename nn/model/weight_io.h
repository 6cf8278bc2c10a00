#pragma once
// Weight files of the pointmap network.
//  - safetensors (the Hugging Face model.safetensors of the official models loads as is; any
//    float dtype is converted to F32); save writes F32 tensors with the canonical names of
//    weight_table() in table order, atomically.
//  - PyTorch .pth (torch zip + pickle, read without executing anything by
//    core::TorchCheckpoint): the state dict under "model" (official checkpoints) or, when the
//    root has no "model", the root dict itself.
// Names: the DPT convs scratch.layerN_rn are also accepted under their alias
// scratch.layer_rn.{N-1} (both appear in the official .pth; equal values). A load checks the
// whole file first and throws one core::InputError listing every missing, unexpected and
// wrongly shaped tensor by name and shape; nothing is assigned then.
#include <optional>
#include <string>
#include <vector>

#include "core/util/fs.h"
#include "nn/model/pointmap_net.h"

namespace host3r::nn {

struct LoadOptions {
  // A model with a matching head may load a file without one (a DUSt3R file as the start of
  // MASt3R-style training): its `*.head_local_features.*` tensors keep their current values.
  bool allow_missing_matching_head = false;
};
// Each returns the names of the model's tensors the file did not set (empty unless allowed).
std::vector<std::string> load_safetensors(PointmapNet& net, const core::fs::path& path, const LoadOptions& options = {});
std::vector<std::string> load_pth(PointmapNet& net, const core::fs::path& path, const LoadOptions& options = {});
// By extension: .safetensors or .pth/.pt/.bin (torch zip).
std::vector<std::string> load_weights(PointmapNet& net, const core::fs::path& path, const LoadOptions& options = {});
void save_safetensors(const PointmapNet& net, const core::fs::path& path);

// Metadata key of a model file that carries its PointmapNetConfig as YAML text, so that a
// weights path alone is enough to build the network (written by train/, read by infer/).
inline constexpr const char* kModelConfigMetadataKey = "host3r.model_config";
// The parsed kModelConfigMetadataKey metadata of a safetensors file; nullopt when absent.
// Throws core::InputError naming the file when the file or the YAML is bad.
std::optional<PointmapNetConfig> read_model_config_metadata(const core::fs::path& path);

// Canonical name of a checkpoint name: maps "<h>.dpt.scratch.layer_rn.<i>.weight" to
// "<h>.dpt.scratch.layer<i+1>_rn.weight"; other names are returned unchanged.
std::string canonical_weight_name(const std::string& name);

// Converts a .pth state dict to safetensors without a config: every float tensor under
// "model" (or the root), aliases dropped where the canonical name exists, stored F32.
// Returns the number of tensors written.
size_t convert_pth_to_safetensors(const core::fs::path& in, const core::fs::path& out);

}  // namespace host3r::nn
