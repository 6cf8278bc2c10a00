#include "train/optimizer.h"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "core/io/safetensors.h"
#include "core/util/check.h"
#include "nn/optim/grad_norm.h"

namespace host3r::train {

void OptimOptions::check() const {
  if (batch_size < 1) core::throw_input_error("optim.batch_size must be >= 1, got {}", batch_size);
  if (accumulation < 1) core::throw_input_error("optim.accumulation must be >= 1, got {}", accumulation);
  if (steps < 1) core::throw_input_error("optim.steps must be >= 1, got {}", steps);
  if (!(lr > 0) || !(min_lr >= 0) || min_lr > lr)
    core::throw_input_error("optim: need 0 <= min_lr <= lr and lr > 0, got lr {} min_lr {}", lr, min_lr);
  if (warmup_steps < 0) core::throw_input_error("optim.warmup_steps must be >= 0, got {}", warmup_steps);
  if (!(beta1 >= 0 && beta1 < 1) || !(beta2 >= 0 && beta2 < 1))
    core::throw_input_error("optim: betas must be in [0, 1), got {} {}", beta1, beta2);
  if (!(eps > 0)) core::throw_input_error("optim.eps must be > 0, got {}", eps);
  if (!(weight_decay >= 0)) core::throw_input_error("optim.weight_decay must be >= 0, got {}", weight_decay);
  if (!(clip_grad_norm >= 0)) core::throw_input_error("optim.clip_grad_norm must be >= 0, got {}", clip_grad_norm);
  if (!(alpha > 0)) core::throw_input_error("optim.alpha must be > 0, got {}", alpha);
  if (!(cross_view_weight > 0) || !std::isfinite(cross_view_weight))
    core::throw_input_error("optim.cross_view_weight must be finite and > 0, got {}", cross_view_weight);
  if (!(pose_weight >= 0) || !std::isfinite(pose_weight))
    core::throw_input_error("optim.pose_weight must be finite and >= 0, got {}", pose_weight);
  if (!(matching_weight >= 0)) core::throw_input_error("optim.matching_weight must be >= 0, got {}", matching_weight);
  if (!(matching_temperature > 0))
    core::throw_input_error("optim.matching_temperature must be > 0, got {}", matching_temperature);
  if (!(matching_alpha >= 0)) core::throw_input_error("optim.matching_alpha must be >= 0, got {}", matching_alpha);
  if (max_bad_steps < 1) core::throw_input_error("optim.max_bad_steps must be >= 1, got {}", max_bad_steps);
}

double learning_rate(const OptimOptions& o, int64_t step) {
  if (step < o.warmup_steps) return o.lr * double(step + 1) / double(o.warmup_steps);
  const int64_t span = o.steps - o.warmup_steps;
  if (span <= 0 || step >= o.steps) return o.min_lr;
  const double t = double(step - o.warmup_steps) / double(span);
  return o.min_lr + 0.5 * (o.lr - o.min_lr) * (1.0 + std::cos(M_PI * t));
}

bool no_weight_decay(const std::string& name, const nn::Dims& shape) {
  return shape.size() <= 1 || name == "mask_token";
}

namespace {

// optim.lr_scale parsed. Throws core::InputError on an entry that is not "prefix=factor" with a
// non-empty prefix and a finite factor > 0, or on a prefix given twice.
std::vector<LrScale> parse_lr_scale(const std::vector<std::string>& entries) {
  std::vector<LrScale> out;
  for (const std::string& e : entries) {
    const size_t eq = e.rfind('=');
    double factor = 0;
    bool ok = eq != std::string::npos && eq > 0 && eq + 1 < e.size();
    if (ok) {
      const std::string number = e.substr(eq + 1);
      char* end = nullptr;
      factor = std::strtod(number.c_str(), &end);
      ok = end == number.c_str() + number.size() && std::isfinite(factor) && factor > 0;
    }
    if (!ok) core::throw_input_error("optim.lr_scale: entry '{}', expected 'prefix=factor' with a factor > 0", e);
    const std::string prefix = e.substr(0, eq);
    for (const LrScale& s : out)
      if (s.prefix == prefix) core::throw_input_error("optim.lr_scale: prefix '{}' is given twice", prefix);
    out.push_back({prefix, factor, 0});
  }
  return out;
}

}  // namespace

TrainOptimizer::TrainOptimizer(const nn::PointmapNet& net, const OptimOptions& options) : options_(options) {
  std::vector<bool> used(options.freeze.size(), false);
  scales_ = parse_lr_scale(options.lr_scale);
  std::vector<bool> scale_used(scales_.size(), false);
  std::vector<std::vector<nn::Tensor>> members;
  for (const auto& spec : net.table()) {
    nn::Tensor p = net.param(spec.name);
    bool frozen = spec.name == "mask_token";  // unused by the forward pass: never gets a gradient
    for (size_t k = 0; k < options.freeze.size(); ++k)
      if (spec.name.rfind(options.freeze[k], 0) == 0) {
        frozen = true;
        used[k] = true;
      }
    p.set_requires_grad(!frozen);
    if (frozen) continue;
    const bool d = !no_weight_decay(spec.name, spec.shape);
    LrScale* scale = nullptr;  // the longest matching prefix's entry
    for (size_t k = 0; k < scales_.size(); ++k)
      if (spec.name.rfind(scales_[k].prefix, 0) == 0) {
        scale_used[k] = true;
        if (!scale || scales_[k].prefix.size() > scale->prefix.size()) scale = &scales_[k];
      }
    const double factor = scale ? scale->factor : 1.0;
    if (scale) scale->parameters += p.numel();
    size_t g = 0;
    while (g < groups_.size() && !(groups_[g].decay == d && groups_[g].factor == factor)) ++g;
    if (g == groups_.size()) {
      groups_.push_back({d, factor, nullptr});
      members.emplace_back();
    }
    slots_.push_back({spec.name, p, g, members[g].size()});
    names_.push_back(spec.name);
    members[g].push_back(p);
  }
  for (size_t k = 0; k < used.size(); ++k)
    if (!used[k]) core::throw_input_error("optim.freeze: prefix '{}' matches no parameter", options.freeze[k]);
  for (size_t k = 0; k < scales_.size(); ++k)
    if (!scale_used[k])
      core::throw_input_error("optim.lr_scale: prefix '{}' matches no trainable parameter", scales_[k].prefix);
  if (slots_.empty()) core::throw_input_error("optim.freeze: every parameter is frozen");
  for (size_t g = 0; g < groups_.size(); ++g) {
    const nn::AdamWOptions o{float(options.lr * groups_[g].factor), float(options.beta1), float(options.beta2),
                             float(options.eps), groups_[g].decay ? float(options.weight_decay) : 0.0f};
    groups_[g].adamw = std::make_unique<nn::AdamW>(members[g], o);
  }
}

double TrainOptimizer::lr_factor(const std::string& name) const {
  for (const Slot& s : slots_)
    if (s.name == name) return groups_[s.group].factor;
  core::throw_input_error("optimizer: '{}' is not a trainable parameter", name);
}

void TrainOptimizer::zero_grad() {
  for (Group& g : groups_) g.adamw->zero_grad();
}

double TrainOptimizer::grad_norm() const { return nn::grad_norm(params()); }

void TrainOptimizer::scale_grads(double f) { nn::scale_grads(params(), float(f)); }

// Decoupled weight decay scales with each group's rate (p -= lr * factor * wd * p), as in
// PyTorch's AdamW with per-group lr.
void TrainOptimizer::step(double lr) {
  for (Group& g : groups_) {
    g.adamw->set_lr(float(lr * g.factor));
    g.adamw->step();
  }
}

std::vector<nn::Tensor> TrainOptimizer::params() const {
  std::vector<nn::Tensor> out;
  for (const Slot& s : slots_) out.push_back(s.param);
  return out;
}

int64_t TrainOptimizer::num_trainable() const {
  int64_t n = 0;
  for (const Slot& s : slots_) n += s.param.numel();
  return n;
}

const nn::Tensor& TrainOptimizer::moment(const Slot& s, bool second) const {
  const nn::AdamW& o = *groups_[s.group].adamw;
  return second ? o.exp_avg_sq(s.index) : o.exp_avg(s.index);
}

void TrainOptimizer::save(const core::fs::path& path) const {
  core::SafetensorsWriter w;
  for (const Slot& s : slots_) {
    for (bool second : {false, true}) {
      const nn::Tensor& m = moment(s, second);
      const auto shape = m.shape().to_vector();
      w.add_view((second ? "exp_avg_sq." : "exp_avg.") + s.name, core::DType::kF32,
                 std::vector<int64_t>(shape.begin(), shape.end()),
                 std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(m.data()), size_t(m.numel()) * 4));
    }
  }
  w.set_metadata("steps", std::to_string(steps()));
  w.set_metadata("format", "host3r.adamw");
  w.write(path);
}

void TrainOptimizer::load(const core::fs::path& path, int64_t expected_steps) {
  const core::SafetensorsFile f = core::SafetensorsFile::open(path);
  const auto it = f.metadata().find("steps");
  if (it == f.metadata().end()) core::throw_input_error("{}: no metadata 'steps' (not an optimiser state)", path.string());
  int64_t saved_steps = 0;
  try {
    saved_steps = std::stoll(it->second);
  } catch (const std::exception&) {
    core::throw_input_error("{}: metadata 'steps' is '{}', expected an integer", path.string(), it->second);
  }
  std::vector<std::vector<float>> values;
  for (const Slot& s : slots_)
    for (bool second : {false, true}) {
      const nn::Tensor& m = moment(s, second);
      const auto shape = m.shape().to_vector();
      const std::string name = (second ? "exp_avg_sq." : "exp_avg.") + s.name;
      if (!f.contains(name))
        core::throw_input_error("{}: no tensor '{}' (the optimiser state does not match the trainable parameters)",
                                path.string(), name);
      values.push_back(f.read_f32(name, std::vector<int64_t>(shape.begin(), shape.end())));
    }
  size_t k = 0;
  for (const Slot& s : slots_)
    for (bool second : {false, true}) {
      const nn::Tensor& m = moment(s, second);
      std::memcpy(m.data(), values[k++].data(), size_t(m.numel()) * sizeof(float));
    }
  if (saved_steps != expected_steps)
    core::throw_input_error("{}: optimiser state has {} steps, the trainer state expects {} (its steps minus the "
                            "skipped ones): the two files are not of one checkpoint",
                            path.string(), saved_steps, expected_steps);
  zero_grad();
  for (Group& g : groups_) g.adamw->set_steps(saved_steps);
}

}  // namespace host3r::train
