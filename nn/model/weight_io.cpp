#include "nn/model/weight_io.h"

#include <fmt/format.h>

#include <cstring>
#include <functional>
#include <map>
#include <set>

#include "core/io/pickle.h"
#include "core/io/config.h"
#include "core/io/safetensors.h"
#include "core/util/check.h"

namespace host3r::nn {
namespace {

struct SourceTensor {
  std::vector<int64_t> shape;
  std::function<std::vector<float>()> read;
};

std::string shape_text(const std::vector<int64_t>& s) {
  std::string out = "[";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}

bool is_matching_head(const std::string& name) { return name.find(".head_local_features.") != std::string::npos; }

// Checks all names and shapes, then copies. `file` names the source in messages. Returns the
// tensors left at their current values (missing matching head, when allowed).
std::vector<std::string> assign(PointmapNet& net, const std::map<std::string, SourceTensor>& src,
                                const std::string& file, const LoadOptions& options) {
  std::vector<std::string> left;
  std::map<std::string, const SourceTensor*> by_canonical;
  std::vector<std::string> problems;
  for (const auto& [name, t] : src) {
    const std::string c = canonical_weight_name(name);
    if (!net.has(c)) {
      problems.push_back(fmt::format("unexpected tensor '{}' {}", name, shape_text(t.shape)));
      continue;
    }
    // Prefer the canonical entry when a file holds both names.
    if (c == name || by_canonical.count(c) == 0) by_canonical[c] = &t;
  }
  for (const auto& w : net.table()) {
    const auto it = by_canonical.find(w.name);
    if (it == by_canonical.end() && options.allow_missing_matching_head && is_matching_head(w.name)) {
      left.push_back(w.name);
    } else if (it == by_canonical.end()) {
      problems.push_back(fmt::format("missing tensor '{}' {}", w.name, w.shape.str()));
    } else if (it->second->shape != w.shape.to_vector()) {
      problems.push_back(fmt::format("tensor '{}' has shape {}, expected {}", w.name, shape_text(it->second->shape),
                                     w.shape.str()));
    }
  }
  if (!problems.empty()) {
    std::string msg = fmt::format("{}: does not match the model ({} problems):", file, problems.size());
    for (const auto& p : problems) msg += "\n  " + p;
    throw core::InputError(msg);
  }
  for (const auto& w : net.table()) {
    if (by_canonical.count(w.name) == 0) continue;  // left (checked above)
    const std::vector<float> v = by_canonical.at(w.name)->read();
    const Tensor& t = net.param(w.name);
    HOST3R_CHECK(t.is_contiguous() && static_cast<int64_t>(v.size()) == t.numel());
    std::memcpy(t.data(), v.data(), v.size() * sizeof(float));
  }
  return left;
}

std::map<std::string, core::TorchTensor> pth_state_dict(const core::TorchCheckpoint& ckpt) {
  return ckpt.root().get("model") != nullptr ? ckpt.state_dict("model") : ckpt.state_dict("");
}

}  // namespace

std::string canonical_weight_name(const std::string& name) {
  static const std::string kAlias = ".dpt.scratch.layer_rn.";
  const size_t at = name.find(kAlias);
  if (at == std::string::npos) return name;
  const size_t num = at + kAlias.size();
  const size_t dot = name.find('.', num);
  if (dot == std::string::npos || dot == num || name.substr(dot) != ".weight") return name;
  const std::string digits = name.substr(num, dot - num);
  if (digits.size() != 1 || digits[0] < '0' || digits[0] > '3') return name;
  return name.substr(0, at) + ".dpt.scratch.layer" + std::to_string(digits[0] - '0' + 1) + "_rn.weight";
}

std::vector<std::string> load_safetensors(PointmapNet& net, const core::fs::path& path, const LoadOptions& options) {
  const core::SafetensorsFile file = core::SafetensorsFile::open(path);
  std::map<std::string, SourceTensor> src;
  for (const auto& t : file.tensors()) {
    const std::string name = t.name;
    src[name] = SourceTensor{t.shape, [&file, name] { return file.read_f32(name); }};
  }
  return assign(net, src, path.string(), options);
}

std::vector<std::string> load_pth(PointmapNet& net, const core::fs::path& path, const LoadOptions& options) {
  const core::TorchCheckpoint ckpt = core::TorchCheckpoint::open(path);
  const auto sd = pth_state_dict(ckpt);
  std::map<std::string, SourceTensor> src;
  for (const auto& [name, t] : sd) {
    const core::TorchTensor* tp = &t;
    src[name] = SourceTensor{t.shape, [tp] { return tp->to_f32(); }};
  }
  return assign(net, src, path.string(), options);
}

std::vector<std::string> load_weights(PointmapNet& net, const core::fs::path& path, const LoadOptions& options) {
  const std::string ext = path.extension().string();
  if (ext == ".safetensors") return load_safetensors(net, path, options);
  if (ext == ".pth" || ext == ".pt" || ext == ".bin") return load_pth(net, path, options);
  core::throw_input_error("{}: unknown weight file type '{}' (expected .safetensors or .pth)", path.string(), ext);
}

void save_safetensors(const PointmapNet& net, const core::fs::path& path) {
  core::SafetensorsWriter writer;
  std::vector<Tensor> keep;
  for (const auto& w : net.table()) {
    Tensor t = net.param(w.name).contiguous();
    keep.push_back(t);
    writer.add_view(w.name, core::DType::kF32, w.shape.to_vector(),
                    std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(t.data()), t.numel() * sizeof(float)));
  }
  writer.set_metadata("format", "pt");
  writer.write(path);
}

size_t convert_pth_to_safetensors(const core::fs::path& in, const core::fs::path& out) {
  const core::TorchCheckpoint ckpt = core::TorchCheckpoint::open(in);
  const auto sd = pth_state_dict(ckpt);
  std::set<std::string> names;
  for (const auto& [name, t] : sd) names.insert(name);
  core::SafetensorsWriter writer;
  for (const auto& [name, t] : sd) {
    if (!core::is_float(t.dtype)) continue;
    const std::string c = canonical_weight_name(name);
    if (c != name && names.count(c) != 0) continue;
    const std::vector<float> v = t.to_f32();
    writer.add<float>(c, t.shape, std::span<const float>(v));
  }
  writer.set_metadata("format", "pt");
  writer.write(out);
  return writer.size();
}

std::optional<PointmapNetConfig> read_model_config_metadata(const core::fs::path& path) {
  const core::SafetensorsFile file = core::SafetensorsFile::open(path);
  const auto it = file.metadata().find(kModelConfigMetadataKey);
  if (it == file.metadata().end()) return std::nullopt;
  PointmapNetConfig config = core::parse_config<PointmapNetConfig>(
      it->second, path.string() + " metadata '" + kModelConfigMetadataKey + "'");
  // The network is built from this config before its weights are read: a file whose tensors
  // could not fill it (metadata edited, tensors stripped) is refused before the model's memory
  // is taken, so a few-KB file cannot ask for gigabytes.
  uint64_t file_elements = 0, model_elements = 0;
  for (const auto& t : file.tensors()) file_elements += t.numel();
  for (const WeightSpec& w : weight_table(config)) {
    const std::optional<uint64_t> n = core::shape_numel(w.shape.to_vector());  // nullopt: past 64 bits
    model_elements = !n || *n > UINT64_MAX - model_elements ? UINT64_MAX : model_elements + *n;
  }
  if (model_elements > file_elements) {
    core::throw_input_error(
        "{}: metadata '{}' describes a network of {} weights (enc_dim {}, enc_depth {}, dec_dim {}, dec_depth {}), "
        "the file holds {} tensor elements: the tensors do not match the metadata",
        path.string(), kModelConfigMetadataKey, model_elements, config.enc_dim, config.enc_depth, config.dec_dim,
        config.dec_depth, file_elements);
  }
  return config;
}

}  // namespace host3r::nn
