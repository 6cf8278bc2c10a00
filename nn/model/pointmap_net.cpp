#include "nn/model/pointmap_net.h"

#include <cmath>
#include <stdexcept>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "nn/autograd/graph.h"

namespace host3r::nn {
namespace {

std::string idx(const std::string& prefix, int64_t i) { return prefix + "." + std::to_string(i); }

void add_linear(std::vector<WeightSpec>& t, const std::string& name, int64_t out, int64_t in) {
  t.push_back({name + ".weight", {out, in}});
  t.push_back({name + ".bias", {out}});
}
void add_norm(std::vector<WeightSpec>& t, const std::string& name, int64_t dim) {
  t.push_back({name + ".weight", {dim}});
  t.push_back({name + ".bias", {dim}});
}
void add_conv(std::vector<WeightSpec>& t, const std::string& name, int64_t out, int64_t in, int64_t k,
              bool bias = true) {
  t.push_back({name + ".weight", {out, in, k, k}});
  if (bias) t.push_back({name + ".bias", {out}});
}

void add_dpt(std::vector<WeightSpec>& t, const std::string& h, const PointmapNetConfig& c) {
  const auto& L = c.dpt_layer_dims;
  const int64_t in[4] = {c.enc_dim, c.dec_dim, c.dec_dim, c.dec_dim};
  const int64_t F = c.dpt_feature_dim;
  const std::string ap = h + ".dpt.act_postprocess";
  add_conv(t, ap + ".0.0", L[0], in[0], 1);
  // ConvTranspose2d weights are [Cin, Cout, k, k].
  t.push_back({ap + ".0.1.weight", {L[0], L[0], 4, 4}});
  t.push_back({ap + ".0.1.bias", {L[0]}});
  add_conv(t, ap + ".1.0", L[1], in[1], 1);
  t.push_back({ap + ".1.1.weight", {L[1], L[1], 2, 2}});
  t.push_back({ap + ".1.1.bias", {L[1]}});
  add_conv(t, ap + ".2.0", L[2], in[2], 1);
  add_conv(t, ap + ".3.0", L[3], in[3], 1);
  add_conv(t, ap + ".3.1", L[3], L[3], 3);
  const std::string s = h + ".dpt.scratch";
  for (int i = 0; i < 4; ++i) add_conv(t, s + ".layer" + std::to_string(i + 1) + "_rn", F, L[i], 3, false);
  for (int i = 1; i <= 4; ++i) {
    const std::string r = s + ".refinenet" + std::to_string(i);
    add_conv(t, r + ".out_conv", F, F, 1);
    for (int u = 1; u <= 2; ++u) {
      add_conv(t, r + ".resConfUnit" + std::to_string(u) + ".conv1", F, F, 3);
      add_conv(t, r + ".resConfUnit" + std::to_string(u) + ".conv2", F, F, 3);
    }
  }
  add_conv(t, h + ".dpt.head.0", c.dpt_last_dim, F, 3);
  add_conv(t, h + ".dpt.head.2", c.dpt_last_dim, c.dpt_last_dim, 3);
  add_conv(t, h + ".dpt.head.4", 4, c.dpt_last_dim, 1);
}

void add_encoder_block(std::vector<WeightSpec>& t, const std::string& b, int64_t d, int64_t hidden) {
  add_norm(t, b + ".norm1", d);
  add_linear(t, b + ".attn.qkv", 3 * d, d);
  add_linear(t, b + ".attn.proj", d, d);
  add_norm(t, b + ".norm2", d);
  add_linear(t, b + ".mlp.fc1", hidden, d);
  add_linear(t, b + ".mlp.fc2", d, hidden);
}

void add_decoder_block(std::vector<WeightSpec>& t, const std::string& b, int64_t d, int64_t hidden) {
  add_norm(t, b + ".norm1", d);
  add_linear(t, b + ".attn.qkv", 3 * d, d);
  add_linear(t, b + ".attn.proj", d, d);
  add_linear(t, b + ".cross_attn.projq", d, d);
  add_linear(t, b + ".cross_attn.projk", d, d);
  add_linear(t, b + ".cross_attn.projv", d, d);
  add_linear(t, b + ".cross_attn.proj", d, d);
  add_norm(t, b + ".norm2", d);
  add_norm(t, b + ".norm3", d);
  add_norm(t, b + ".norm_y", d);
  add_linear(t, b + ".mlp.fc1", hidden, d);
  add_linear(t, b + ".mlp.fc2", d, hidden);
}

// Tokens [B, h*w, C] -> feature map [B, C, h, w].
Tensor tokens_to_map(const Tensor& tokens, int64_t h, int64_t w) {
  return reshape(transpose(tokens, 1, 2), {tokens.size(0), tokens.size(2), h, w});
}

// PyTorch's default Conv/Linear initialisation bound: uniform(-1/sqrt(fan_in), 1/sqrt(fan_in)).
void fill_uniform(const Tensor& t, core::Rng& rng, double bound) {
  float* d = t.data();
  for (int64_t i = 0; i < t.numel(); ++i) d[i] = static_cast<float>(rng.uniform(-bound, bound));
}

bool ends_with(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::vector<WeightSpec> weight_table(const PointmapNetConfig& c) {
  std::vector<WeightSpec> t;
  const int64_t p = c.patch_size;
  t.push_back({"mask_token", {1, 1, c.dec_dim}});
  add_conv(t, "patch_embed.proj", c.enc_dim, 3, p);
  for (size_t i = 0; i < c.conv_stem.size(); ++i)
    add_conv(t, "patch_embed.stem." + std::to_string(i), c.conv_stem[i], i == 0 ? 3 : c.conv_stem[i - 1], 3);
  if (!c.conv_stem.empty()) add_conv(t, "patch_embed.stem_out", c.enc_dim, c.conv_stem.back(), 1);
  for (int64_t i = 0; i < c.enc_depth; ++i) add_encoder_block(t, idx("enc_blocks", i), c.enc_dim, c.enc_dim * c.mlp_ratio);
  add_norm(t, "enc_norm", c.enc_dim);
  add_linear(t, "decoder_embed", c.dec_dim, c.enc_dim);
  for (int64_t i = 0; i < c.dec_depth; ++i) add_decoder_block(t, idx("dec_blocks", i), c.dec_dim, c.dec_dim * c.mlp_ratio);
  add_norm(t, "dec_norm", c.dec_dim);
  for (int64_t i = 0; i < c.dec_depth; ++i) add_decoder_block(t, idx("dec_blocks2", i), c.dec_dim, c.dec_dim * c.mlp_ratio);
  for (const char* h : {"downstream_head1", "downstream_head2"}) {
    if (c.head == HeadKind::kLinear) {
      add_linear(t, std::string(h) + ".proj", 4 * p * p, c.dec_dim);
    } else {
      add_dpt(t, h, c);
    }
    if (c.has_matching_head()) {
      const int64_t in = c.enc_dim + c.dec_dim, hidden = c.desc_mlp_ratio * in;
      const std::string m = std::string(h) + ".head_local_features";
      add_linear(t, m + ".fc1", hidden, in);
      const int64_t sg = c.desc_shuffle();
      add_linear(t, m + ".fc2", (c.desc_dim + (c.desc_conf ? 1 : 0)) * sg * sg, hidden);
    }
  }
  return t;
}

PointmapNet::PointmapNet(PointmapNetConfig config) : config_(std::move(config)), table_(weight_table(config_)) {
  config_.check();
  for (const auto& w : table_) params_.emplace(w.name, Tensor::zeros(w.shape));
}

const Tensor& PointmapNet::param(const std::string& name) const {
  const auto it = params_.find(name);
  if (it == params_.end()) throw std::out_of_range("PointmapNet: no parameter '" + name + "'");
  return it->second;
}

std::vector<Tensor> PointmapNet::parameters() const {
  std::vector<Tensor> out;
  out.reserve(table_.size());
  for (const auto& w : table_) out.push_back(params_.at(w.name));
  return out;
}

int64_t PointmapNet::num_parameters() const {
  int64_t n = 0;
  for (const auto& w : table_) n += w.shape.numel();
  return n;
}

void PointmapNet::set_requires_grad(bool value) {
  for (auto& [name, t] : params_) t.set_requires_grad(value);
}

void PointmapNet::init_vit(core::Rng& rng) {
  for (const auto& w : table_) {
    const Tensor& t = params_.at(w.name);
    const bool is_bias = ends_with(w.name, ".bias");
    const bool is_dpt = w.name.find(".dpt.") != std::string::npos;
    const bool is_stem = w.name.compare(0, 16, "patch_embed.stem") == 0;
    const bool is_norm = w.name.find("norm") != std::string::npos;  // norm1/2/3, norm_y, enc_norm, dec_norm
    if (w.name.compare(0, 20, "patch_embed.stem_out") == 0) {
      t.fill_(0.0f);  // the stem starts as no change to the tokens
    } else if (w.name == "mask_token") {
      float* d = t.data();
      for (int64_t i = 0; i < t.numel(); ++i) d[i] = static_cast<float>(rng.normal(0.0, 0.02));
    } else if (is_dpt || is_stem) {
      // fan_in of Conv2d is Cin*k*k; of ConvTranspose2d (weight [Cin, Cout, k, k]) PyTorch uses
      // dim 1 * k * k, i.e. Cout*k*k.
      const Dims& s = is_bias ? params_.at(w.name.substr(0, w.name.size() - 5) + ".weight").shape() : w.shape;
      const int64_t fan_in = s[1] * s[2] * s[3];
      fill_uniform(t, rng, 1.0 / std::sqrt(static_cast<double>(fan_in)));
    } else if (is_norm && !is_bias) {
      t.fill_(1.0f);
    } else if (is_bias) {
      t.fill_(0.0f);
    } else {
      // Linear [out, in] and the patch embedding viewed as [out, in*k*k]: xavier uniform.
      const int64_t fan_out = w.shape[0];
      const int64_t fan_in = w.shape.numel() / fan_out;
      fill_uniform(t, rng, std::sqrt(6.0 / static_cast<double>(fan_in + fan_out)));
    }
  }
}

Tensor PointmapNet::self_attention(const std::string& prefix, const Tensor& x, int64_t heads,
                                   const RopePositions& pos) const {
  const int64_t B = x.size(0), N = x.size(1), C = x.size(2), D = C / heads;
  const Tensor qkv =
      permute(reshape(linear(x, p(prefix + ".qkv.weight"), p(prefix + ".qkv.bias")), {B, N, 3, heads, D}),
              {2, 0, 3, 1, 4});
  const Tensor q = rope2d(select(qkv, 0, 0), pos, config_.rope_base);
  const Tensor k = rope2d(select(qkv, 0, 1), pos, config_.rope_base);
  const Tensor o = attention(q, k, select(qkv, 0, 2));
  return linear(reshape(transpose(o, 1, 2), {B, N, C}), p(prefix + ".proj.weight"), p(prefix + ".proj.bias"));
}

Tensor PointmapNet::cross_attention(const std::string& prefix, const Tensor& x, const Tensor& y, int64_t heads,
                                    const RopePositions& xpos, const RopePositions& ypos) const {
  const int64_t B = x.size(0), Nq = x.size(1), Nk = y.size(1), C = x.size(2), D = C / heads;
  auto split = [&](const Tensor& t, const std::string& name, int64_t n) {
    return transpose(reshape(linear(t, p(prefix + "." + name + ".weight"), p(prefix + "." + name + ".bias")),
                             {B, n, heads, D}),
                     1, 2);
  };
  const Tensor q = rope2d(split(x, "projq", Nq), xpos, config_.rope_base);
  const Tensor k = rope2d(split(y, "projk", Nk), ypos, config_.rope_base);
  const Tensor v = split(y, "projv", Nk);
  const Tensor o = attention(q, k, v);
  return linear(reshape(transpose(o, 1, 2), {B, Nq, C}), p(prefix + ".proj.weight"), p(prefix + ".proj.bias"));
}

Tensor PointmapNet::mlp(const std::string& prefix, const Tensor& x) const {
  return linear(gelu(linear(x, p(prefix + ".fc1.weight"), p(prefix + ".fc1.bias"))), p(prefix + ".fc2.weight"),
                p(prefix + ".fc2.bias"));
}

Tensor PointmapNet::encoder_block(int64_t i, const Tensor& x, const RopePositions& pos) const {
  const std::string b = idx("enc_blocks", i);
  const float eps = 1e-6f;
  Tensor h = add(x, self_attention(b + ".attn", layer_norm(x, p(b + ".norm1.weight"), p(b + ".norm1.bias"), eps),
                                   config_.enc_heads, pos));
  return add(h, mlp(b + ".mlp", layer_norm(h, p(b + ".norm2.weight"), p(b + ".norm2.bias"), eps)));
}

Tensor PointmapNet::decoder_block(const std::string& b, const Tensor& x, const Tensor& y, const RopePositions& xpos,
                                  const RopePositions& ypos) const {
  const float eps = 1e-6f;
  Tensor h = add(x, self_attention(b + ".attn", layer_norm(x, p(b + ".norm1.weight"), p(b + ".norm1.bias"), eps),
                                   config_.dec_heads, xpos));
  const Tensor yn = layer_norm(y, p(b + ".norm_y.weight"), p(b + ".norm_y.bias"), eps);
  h = add(h, cross_attention(b + ".cross_attn", layer_norm(h, p(b + ".norm2.weight"), p(b + ".norm2.bias"), eps), yn,
                             config_.dec_heads, xpos, ypos));
  return add(h, mlp(b + ".mlp", layer_norm(h, p(b + ".norm3.weight"), p(b + ".norm3.bias"), eps)));
}

std::vector<Tensor> PointmapNet::block_params(const std::string& prefix) const {
  std::vector<Tensor> out;
  const std::string p = prefix + ".";
  for (const auto& w : table_)
    if (w.name.compare(0, p.size(), p) == 0) out.push_back(params_.at(w.name));
  return out;
}

Tensor PointmapNet::encode(const Tensor& img, int64_t& grid_h, int64_t& grid_w) const {
  const int64_t ps = config_.patch_size;
  if (img.ndim() != 4 || img.size(1) != 3 || img.size(2) % ps != 0 || img.size(3) % ps != 0) {
    throw ShapeError("PointmapNet: image must be [B, 3, H, W] with H, W multiples of " + std::to_string(ps) +
                     ", got " + shape_str(img));
  }
  const int64_t B = img.size(0);
  grid_h = img.size(2) / ps;
  grid_w = img.size(3) / ps;
  // Conv 16x16 stride 16 as one GEMM: patches [B, h*w, 3*ps*ps] in (c, ky, kx) order.
  const Tensor patches = reshape(permute(reshape(img, {B, 3, grid_h, ps, grid_w, ps}), {0, 2, 4, 1, 3, 5}),
                                 {B, grid_h * grid_w, 3 * ps * ps});
  const Tensor& w = p("patch_embed.proj.weight");
  Tensor x = linear(patches, reshape(w, {config_.enc_dim, 3 * ps * ps}), p("patch_embed.proj.bias"));
  if (!config_.conv_stem.empty()) {
    Tensor s = img;
    for (size_t i = 0; i < config_.conv_stem.size(); ++i) {
      const std::string name = "patch_embed.stem." + std::to_string(i);
      s = relu(conv2d(s, p(name + ".weight"), p(name + ".bias"), 2, 1));
    }
    s = conv2d(s, p("patch_embed.stem_out.weight"), p("patch_embed.stem_out.bias"), 1, 0);  // [B, C, h, w]
    x = add(x, transpose(reshape(s, {B, config_.enc_dim, grid_h * grid_w}), 1, 2));
  }
  const RopePositions pos = RopePositions::grid(grid_h, grid_w);
  const bool ckpt = recompute_ && grad_enabled();
  for (int64_t i = 0; i < config_.enc_depth; ++i) {
    if (ckpt) {
      x = checkpoint([this, i, pos](const std::vector<Tensor>& in) { return encoder_block(i, in[0], pos); }, {x},
                     block_params(idx("enc_blocks", i)));
    } else {
      x = encoder_block(i, x, pos);
    }
  }
  return layer_norm(x, p("enc_norm.weight"), p("enc_norm.bias"), 1e-6f);
}

Tensor PointmapNet::dpt_head(const std::string& h, const std::vector<Tensor>& maps, int64_t gh, int64_t gw) const {
  const std::string ap = h + ".dpt.act_postprocess.";
  auto conv = [&](const Tensor& x, const std::string& name, int64_t stride, int64_t pad, bool bias = true) {
    return conv2d(x, p(name + ".weight"), bias ? p(name + ".bias") : Tensor(), stride, pad);
  };
  std::vector<Tensor> L(4);
  L[0] = conv_transpose2d(conv(tokens_to_map(maps[0], gh, gw), ap + "0.0", 1, 0), p(ap + "0.1.weight"),
                          p(ap + "0.1.bias"), 4, 0);
  L[1] = conv_transpose2d(conv(tokens_to_map(maps[1], gh, gw), ap + "1.0", 1, 0), p(ap + "1.1.weight"),
                          p(ap + "1.1.bias"), 2, 0);
  L[2] = conv(tokens_to_map(maps[2], gh, gw), ap + "2.0", 1, 0);
  L[3] = conv(conv(tokens_to_map(maps[3], gh, gw), ap + "3.0", 1, 0), ap + "3.1", 2, 1);
  const std::string s = h + ".dpt.scratch.";
  for (int i = 0; i < 4; ++i) L[i] = conv(L[i], s + "layer" + std::to_string(i + 1) + "_rn", 1, 1, false);

  auto rcu = [&](const Tensor& x, const std::string& name) {
    return add(conv(relu(conv(relu(x), name + ".conv1", 1, 1)), name + ".conv2", 1, 1), x);
  };
  auto fuse = [&](int n, const Tensor& x0, const Tensor* x1) {
    const std::string r = s + "refinenet" + std::to_string(n);
    Tensor out = x0;
    if (x1 != nullptr) out = add(out, rcu(*x1, r + ".resConfUnit1"));
    out = rcu(out, r + ".resConfUnit2");
    out = upsample_bilinear(out, out.size(2) * 2, out.size(3) * 2, true);
    return conv(out, r + ".out_conv", 1, 0);
  };
  Tensor path = fuse(4, L[3], nullptr);
  // Odd token grids: the stride-2 conv rounded up, so crop back to layer 3's extent.
  path = crop(path, 0, 0, L[2].size(2), L[2].size(3));
  path = fuse(3, path, &L[2]);
  path = fuse(2, path, &L[1]);
  path = fuse(1, path, &L[0]);
  Tensor out = conv(path, h + ".dpt.head.0", 1, 1);
  out = upsample_bilinear(out, out.size(2) * 2, out.size(3) * 2, true);
  out = relu(conv(out, h + ".dpt.head.2", 1, 1));
  return conv(out, h + ".dpt.head.4", 1, 0);
}

Tensor PointmapNet::head(int view, const std::vector<Tensor>& maps, int64_t gh, int64_t gw) const {
  const std::string h = view == 1 ? "downstream_head1" : "downstream_head2";
  if (config_.head == HeadKind::kDpt) return dpt_head(h, maps, gh, gw);
  const int64_t ps = config_.patch_size;
  const Tensor& tokens = maps.back();
  const Tensor feat = linear(tokens, p(h + ".proj.weight"), p(h + ".proj.bias"));  // [B, N, 4*ps*ps]
  return pixel_shuffle(tokens_to_map(feat, gh, gw), ps);
}

ViewOutput PointmapNet::postprocess(const Tensor& raw) {
  const Tensor f = permute(raw, {0, 2, 3, 1});  // [B, H, W, 4]
  const Tensor xyz = slice(f, 3, 0, 3);
  const Tensor d = norm(xyz, {3}, true);
  ViewOutput out;
  out.pts3d = mul(div(xyz, clamp_min(d, 1e-8f)), expm1(d));
  out.conf = add(exp(select(f, 3, 3)), 1.0f);
  return out;
}

Tensor PointmapNet::local_features(int view, const Tensor& enc_tokens, const Tensor& dec_tokens, int64_t gh,
                                   int64_t gw) const {
  const std::string m = std::string(view == 1 ? "downstream_head1" : "downstream_head2") + ".head_local_features";
  const Tensor x = concat({enc_tokens, dec_tokens}, 2);
  const Tensor feat = linear(gelu(linear(x, p(m + ".fc1.weight"), p(m + ".fc1.bias"))), p(m + ".fc2.weight"),
                             p(m + ".fc2.bias"));  // [B, N, (d + c) s^2]
  const int64_t sg = config_.desc_shuffle(), ps = config_.patch_size;
  const Tensor map = pixel_shuffle(tokens_to_map(feat, gh, gw), sg);
  if (sg == ps) return map;
  return upsample_bilinear(map, gh * ps, gw * ps, false);
}

void PointmapNet::describe(const Tensor& raw, ViewOutput& out) const {
  const int64_t d = config_.desc_dim;
  const Tensor f = permute(raw, {0, 2, 3, 1});  // [B, H, W, d (+1)]
  const Tensor desc = slice(f, 3, 0, d);
  out.desc = div(desc, clamp_min(norm(desc, {3}, true), 1e-8f));
  if (config_.desc_conf) out.desc_conf = exp(select(f, 3, d));
}

PointmapNet::Encoded PointmapNet::encode_views(const Tensor& img) const {
  Encoded e;
  e.tokens = encode(img, e.grid_h, e.grid_w);
  return e;
}

PairOutput PointmapNet::forward(const Tensor& img1, const Tensor& img2, PairTrace* trace) const {
  if (img1.ndim() != 4 || img2.ndim() != 4 || img1.size(0) != img2.size(0)) {
    throw ShapeError("PointmapNet: views must be [B, 3, H, W] with one batch size, got " + shape_str(img1) + " and " +
                     shape_str(img2));
  }
  if (img1.shape() == img2.shape()) {
    // One encoder pass over both views (shared weights): larger GEMMs.
    const int64_t B = img1.size(0);
    const Encoded e = encode_views(concat({img1, img2}, 0));
    return decode({slice(e.tokens, 0, 0, B), e.grid_h, e.grid_w}, {slice(e.tokens, 0, B, 2 * B), e.grid_h, e.grid_w},
                  trace);
  }
  return decode(encode_views(img1), encode_views(img2), trace);
}

PairOutput PointmapNet::decode(const Encoded& view1, const Encoded& view2, PairTrace* trace) const {
  if (view1.tokens.ndim() != 3 || view2.tokens.ndim() != 3 || view1.tokens.size(0) != view2.tokens.size(0)) {
    throw ShapeError("PointmapNet: encoded views must be [B, N, E] with one batch size, got " +
                     shape_str(view1.tokens) + " and " + shape_str(view2.tokens));
  }
  const int64_t h1 = view1.grid_h, w1 = view1.grid_w, h2 = view2.grid_h, w2 = view2.grid_w;
  Tensor e1 = view1.tokens, e2 = view2.tokens;
  const RopePositions pos1 = RopePositions::grid(h1, w1);
  const RopePositions pos2 = RopePositions::grid(h2, w2);
  const bool dpt = config_.head == HeadKind::kDpt;
  const auto hooks = config_.dpt_hooks();
  const int64_t depth = config_.dec_depth;
  // levels[i]: token map i (0 = encoder output, i = decoder block i); only those the head
  // reads are kept unless a trace is wanted, so inference holds at most four maps per view.
  const bool matching = config_.has_matching_head();
  auto wanted = [&](int64_t i) {
    if (trace != nullptr || i == depth || (matching && i == 0)) return true;
    return dpt && (i == hooks[0] || i == hooks[1] || i == hooks[2]);
  };
  std::vector<Tensor> levels1(depth + 1), levels2(depth + 1);
  if (wanted(0)) {
    levels1[0] = e1;
    levels2[0] = e2;
  }
  Tensor x1 = linear(e1, p("decoder_embed.weight"), p("decoder_embed.bias"));
  Tensor x2 = linear(e2, p("decoder_embed.weight"), p("decoder_embed.bias"));
  e1 = Tensor();
  e2 = Tensor();
  const bool ckpt = recompute_ && grad_enabled();
  auto block = [&](const std::string& name, const Tensor& x, const Tensor& y, const RopePositions& xpos,
                   const RopePositions& ypos) {
    if (!ckpt) return decoder_block(name, x, y, xpos, ypos);
    return checkpoint([this, name, xpos, ypos](const std::vector<Tensor>& in) {
                        return decoder_block(name, in[0], in[1], xpos, ypos);
                      },
                      {x, y}, block_params(name));
  };
  for (int64_t i = 1; i <= depth; ++i) {
    Tensor n1 = block(idx("dec_blocks", i - 1), x1, x2, pos1, pos2);
    Tensor n2 = block(idx("dec_blocks2", i - 1), x2, x1, pos2, pos1);
    x1 = std::move(n1);
    x2 = std::move(n2);
    if (i < depth && wanted(i)) {
      levels1[i] = x1;
      levels2[i] = x2;
    }
  }
  levels1[depth] = layer_norm(x1, p("dec_norm.weight"), p("dec_norm.bias"), 1e-6f);
  levels2[depth] = layer_norm(x2, p("dec_norm.weight"), p("dec_norm.bias"), 1e-6f);
  x1 = Tensor();
  x2 = Tensor();
  auto head_inputs = [&](const std::vector<Tensor>& levels) {
    if (!dpt) return std::vector<Tensor>{levels[depth]};
    return std::vector<Tensor>{levels[hooks[0]], levels[hooks[1]], levels[hooks[2]], levels[hooks[3]]};
  };
  Tensor raw1 = head(1, head_inputs(levels1), h1, w1);
  Tensor raw2 = head(2, head_inputs(levels2), h2, w2);
  PairOutput out;
  out.view1 = postprocess(raw1);
  out.view2 = postprocess(raw2);
  Tensor local1, local2;
  if (matching) {
    local1 = local_features(1, levels1[0], levels1[depth], h1, w1);
    local2 = local_features(2, levels2[0], levels2[depth], h2, w2);
    describe(local1, out.view1);
    describe(local2, out.view2);
  }
  if (trace != nullptr) {
    trace->enc1 = levels1[0];
    trace->enc2 = levels2[0];
    trace->dec1.assign(levels1.begin() + 1, levels1.end());
    trace->dec2.assign(levels2.begin() + 1, levels2.end());
    trace->head1 = raw1;
    trace->head2 = raw2;
    trace->local1 = local1;
    trace->local2 = local2;
  }
  return out;
}

PairOutput PointmapNet::infer(const Tensor& img1, const Tensor& img2) const {
  NoGradGuard guard;
  return forward(img1, img2);
}

}  // namespace host3r::nn
