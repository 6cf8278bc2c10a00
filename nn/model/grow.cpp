#include "nn/model/grow.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <string>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace host3r::nn {
namespace {

// The decoder levels the head reads, as a list of increasing level indices ending at depth.
std::vector<int64_t> read_levels(const PointmapNetConfig& c, int64_t depth) {
  PointmapNetConfig d = c;
  d.dec_depth = depth;
  if (c.head != HeadKind::kDpt) return {0, depth};
  const std::array<int64_t, 4> h = d.dpt_hooks();
  return {h.begin(), h.end()};
}

bool is_residual_output(const std::string& suffix) {
  for (const char* p : {"attn.proj.", "cross_attn.proj.", "mlp.fc2."})
    if (suffix.rfind(p, 0) == 0) return true;
  return false;
}

}  // namespace

std::vector<GrownBlock> grown_decoder_layout(const PointmapNetConfig& from, int64_t dec_depth) {
  if (dec_depth < from.dec_depth)
    core::throw_input_error("grow decoder: {} blocks requested, the model has {} (a grown model cannot be shallower)",
                            dec_depth, from.dec_depth);
  const std::vector<int64_t> old_levels = read_levels(from, from.dec_depth), new_levels = read_levels(from, dec_depth);
  HOST3R_CHECK(old_levels.size() == new_levels.size());
  std::vector<GrownBlock> layout;
  for (size_t k = 1; k < old_levels.size(); ++k) {
    const int64_t old_n = old_levels[k] - old_levels[k - 1], new_n = new_levels[k] - new_levels[k - 1];
    if (new_n < old_n)
      core::throw_input_error(
          "grow decoder: {} -> {} blocks would put {} original blocks between the head's levels {} and {} where the "
          "grown model has room for {}; pick a depth whose levels (0, D/2, 3D/4, D) leave at least as many blocks "
          "between each pair (e.g. twice the depth)",
          from.dec_depth, dec_depth, old_n, new_levels[k - 1], new_levels[k], new_n);
    for (int64_t i = 0; i < new_n; ++i) {
      const bool identity = i >= old_n;
      // New blocks copy the block before them (the stretch's last original, or the one before
      // the stretch when it holds none); a model without blocks before has block 0. Every source
      // is below old_levels[k] <= from.dec_depth.
      const int64_t src = identity ? std::max<int64_t>(old_levels[k - 1] + old_n - 1, 0) : old_levels[k - 1] + i;
      layout.push_back({src, identity});
    }
  }
  HOST3R_CHECK(int64_t(layout.size()) == dec_depth);
  return layout;
}

PointmapNet add_conv_stem(const PointmapNet& net, const std::vector<int64_t>& widths, uint64_t seed) {
  if (!net.config().conv_stem.empty())
    core::throw_input_error("add conv stem: the model already has a convolutional stem ({} convolutions)",
                            net.config().conv_stem.size());
  PointmapNetConfig c = net.config();
  c.conv_stem = widths;
  c.check();
  PointmapNet out(c);
  core::Rng rng(seed);
  out.init_vit(rng);  // the stem's tensors (the 1x1 output at zero); the rest is copied below
  for (const WeightSpec& w : net.table()) {
    const Tensor& from = net.param(w.name);
    const Tensor& to = out.param(w.name);
    HOST3R_CHECK(from.shape() == to.shape());
    std::memcpy(to.data(), from.contiguous().data(), sizeof(float) * size_t(to.numel()));
  }
  return out;
}

PointmapNet grow_decoder(const PointmapNet& net, int64_t dec_depth) {
  const std::vector<GrownBlock> layout = grown_decoder_layout(net.config(), dec_depth);
  PointmapNetConfig c = net.config();
  c.dec_depth = dec_depth;
  PointmapNet grown(c);
  for (const WeightSpec& w : grown.table()) {
    std::string source = w.name;
    bool zero = false;
    for (const std::string stack : {"dec_blocks.", "dec_blocks2."}) {
      if (w.name.rfind(stack, 0) != 0) continue;
      const size_t dot = w.name.find('.', stack.size());
      const int64_t i = std::stoll(w.name.substr(stack.size(), dot - stack.size()));
      const std::string suffix = w.name.substr(dot + 1);
      const GrownBlock& b = layout[size_t(i)];
      source = fmt::format("{}{}.{}", stack, b.source, suffix);
      zero = b.identity && is_residual_output(suffix);
    }
    const Tensor& from = net.param(source);
    const Tensor& to = grown.param(w.name);
    HOST3R_CHECK(from.shape() == to.shape());
    if (zero)
      std::memset(to.data(), 0, sizeof(float) * size_t(to.numel()));
    else
      std::memcpy(to.data(), from.contiguous().data(), sizeof(float) * size_t(to.numel()));
  }
  return grown;
}

}  // namespace host3r::nn
