#include "infer/pointmap_source.h"

#include "core/util/check.h"
#include "nn/autograd/graph.h"
#include "nn/model/preprocess.h"

#include <algorithm>

namespace host3r::infer {

NetworkPointmaps::NetworkPointmaps(const nn::PointmapNet& net, const std::vector<core::ImageU8>& images,
                                   bool reuse_encoder)
    : net_(net), reuse_encoder_(reuse_encoder) {
  HOST3R_CHECK(!images.empty());
  width_ = images.front().width;
  height_ = images.front().height;
  for (const core::ImageU8& img : images) {
    HOST3R_CHECK_MSG(img.width == width_ && img.height == height_, "frames differ in size: {}x{} vs {}x{}",
                     img.width, img.height, width_, height_);
    tensors_.push_back(nn::image_to_tensor(img));
  }
  encoded_.resize(tensors_.size());
}

void NetworkPointmaps::encode_missing(const std::vector<int>& frames) {
  std::vector<int> todo;
  for (int f : frames)
    if (!encoded_.at(size_t(f)).defined() && std::find(todo.begin(), todo.end(), f) == todo.end()) todo.push_back(f);
  if (todo.empty()) return;
  std::vector<nn::Tensor> imgs;
  for (int f : todo) imgs.push_back(tensors_[size_t(f)]);
  const nn::PointmapNet::Encoded e = net_.encode_views(nn::concat(imgs, 0));
  grid_h_ = e.grid_h;
  grid_w_ = e.grid_w;
  for (size_t k = 0; k < todo.size(); ++k)
    encoded_[size_t(todo[k])] = nn::slice(e.tokens, 0, int64_t(k), int64_t(k) + 1).contiguous();
}

std::vector<std::vector<float>> NetworkPointmaps::frame_features() {
  nn::NoGradGuard no_grad;
  std::vector<std::vector<float>> out;
  const int n = static_cast<int>(tensors_.size());
  for (int f0 = 0; f0 < n; f0 += 8) {
    std::vector<int> frames;
    for (int f = f0; f < std::min(n, f0 + 8); ++f) frames.push_back(f);
    encode_missing(frames);
    for (int f : frames) {
      const nn::Tensor mean = nn::mean(encoded_[size_t(f)], {1}).contiguous();  // [1, E]
      out.emplace_back(mean.data(), mean.data() + mean.numel());
      if (!reuse_encoder_) encoded_[size_t(f)] = nn::Tensor();  // not kept without reuse
    }
  }
  return out;
}

namespace {
core::Pointmap pointmap_of(const nn::Tensor& pts, int64_t b, int w, int h) {
  core::Pointmap pm(w, h);
  const float* src = pts.data() + b * static_cast<int64_t>(w) * h * 3;
  std::copy(src, src + pm.xyz.size(), pm.xyz.begin());
  return pm;
}
std::vector<float> conf_of(const nn::Tensor& conf, int64_t b, int w, int h) {
  const float* src = conf.data() + b * static_cast<int64_t>(w) * h;
  return {src, src + static_cast<size_t>(w) * h};
}
}  // namespace

std::vector<PairPointmaps> NetworkPointmaps::predict(const std::vector<std::pair<int, int>>& pairs) {
  std::vector<PairPointmaps> out;
  if (pairs.empty()) return out;
  nn::NoGradGuard no_grad;
  std::vector<nn::Tensor> a, b;
  nn::PairOutput res;
  if (reuse_encoder_) {
    std::vector<int> frames;
    for (auto [i, j] : pairs) {
      frames.push_back(i);
      frames.push_back(j);
    }
    encode_missing(frames);
    for (auto [i, j] : pairs) {
      a.push_back(encoded_.at(size_t(i)));
      b.push_back(encoded_.at(size_t(j)));
    }
    res = net_.decode({nn::concat(a, 0), grid_h_, grid_w_}, {nn::concat(b, 0), grid_h_, grid_w_});
  } else {
    for (auto [i, j] : pairs) {
      a.push_back(tensors_.at(i));
      b.push_back(tensors_.at(j));
    }
    res = net_.infer(nn::concat(a, 0), nn::concat(b, 0));
  }
  const nn::Tensor p1 = res.view1.pts3d.contiguous(), c1 = res.view1.conf.contiguous();
  const nn::Tensor p2 = res.view2.pts3d.contiguous(), c2 = res.view2.conf.contiguous();
  const bool desc = res.view1.desc.defined();
  const nn::Tensor d1 = desc ? res.view1.desc.contiguous() : nn::Tensor(), d2 = desc ? res.view2.desc.contiguous() : nn::Tensor();
  const bool dconf = desc && res.view1.desc_conf.defined();
  const nn::Tensor q1 = dconf ? res.view1.desc_conf.contiguous() : nn::Tensor();
  const nn::Tensor q2 = dconf ? res.view2.desc_conf.contiguous() : nn::Tensor();
  auto descriptors = [&](const nn::Tensor& d, const nn::Tensor& q, size_t k) {
    return descriptor_map(width_, height_, static_cast<int>(d.size(3)), d.data(), q.defined() ? q.data() : nullptr, k);
  };
  for (size_t k = 0; k < pairs.size(); ++k) {
    const auto kb = static_cast<int64_t>(k);
    PairPointmaps pm{pointmap_of(p1, kb, width_, height_), conf_of(c1, kb, width_, height_),
                     pointmap_of(p2, kb, width_, height_), conf_of(c2, kb, width_, height_), {}, {}};
    if (desc) {
      pm.desc_a = descriptors(d1, q1, k);
      pm.desc_b = descriptors(d2, q2, k);
    }
    out.push_back(std::move(pm));
  }
  return out;
}

DepthPointmaps::DepthPointmaps(std::vector<std::vector<float>> depths, std::vector<core::PinholeCamera> cameras,
                               std::vector<core::Rigid3d> cam_from_world)
    : cameras_(std::move(cameras)), cam_from_world_(std::move(cam_from_world)) {
  HOST3R_CHECK(!depths.empty() && depths.size() == cameras_.size() && depths.size() == cam_from_world_.size());
  for (size_t f = 0; f < depths.size(); ++f) {
    const core::PinholeCamera& c = cameras_[f];
    HOST3R_CHECK(c.width == cameras_.front().width && c.height == cameras_.front().height);
    own_.push_back(core::depth_to_pointmap(depths[f], c.width, c.height, c));
    valid_.push_back(core::depth_valid_mask(depths[f], c.width, c.height));
  }
}

std::vector<PairPointmaps> DepthPointmaps::predict(const std::vector<std::pair<int, int>>& pairs) {
  std::vector<PairPointmaps> out;
  auto conf = [](const std::vector<uint8_t>& valid) {
    std::vector<float> c(valid.size());
    for (size_t i = 0; i < valid.size(); ++i) c[i] = valid[i] ? 10.0f : 1.0f;
    return c;
  };
  for (auto [a, b] : pairs) {
    out.push_back({own_[a], conf(valid_[a]),
                   core::pointmap_in_other_view(own_[b], cam_from_world_[b], cam_from_world_[a], valid_[b]),
                   conf(valid_[b]), {}, {}});
  }
  return out;
}

}  // namespace host3r::infer
