#include "nn/model/pointmap_net.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>

#include "core/io/config.h"
#include "core/io/io_test_util.h"
#include "core/io/safetensors.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/rng.h"
#include "nn/autograd/buffer_pool.h"
#include "nn/autograd/graph.h"
#include "nn/model/grow.h"
#include "nn/model/preprocess.h"
#include "nn/model/weight_io.h"

namespace host3r::nn {
namespace {

core::fs::path source_dir() {
  const char* s = std::getenv("HOST3R_SOURCE_DIR");
  return s != nullptr ? core::fs::path(s) : core::fs::path(HOST3R_TEST_SOURCE_DIR);
}

PointmapNetConfig load(const std::string& name) {
  return core::load_config<PointmapNetConfig>(source_dir() / "configs/model" / (name + ".yaml"));
}

int64_t count(const std::vector<WeightSpec>& t, const std::vector<std::string>& prefixes) {
  int64_t n = 0;
  for (const auto& w : t) {
    for (const auto& p : prefixes) {
      if (w.name.rfind(p, 0) == 0) {
        n += w.shape.numel();
        break;
      }
    }
  }
  return n;
}

core::fs::path temp_path(const std::string& name) {
  const core::fs::path dir = core::fs::temp_directory_path() / ("host3r_nn_model_test_" + std::to_string(::getpid()));
  core::fs::create_directories(dir);
  return dir / name;
}

TEST(PointmapNet, OfficialParameterCountsMatchTheSpec) {
  const auto dpt = weight_table(load("dust3r_vitl_512_dpt"));
  EXPECT_EQ(count(dpt, {"patch_embed", "enc_blocks", "enc_norm"}), 303098880);
  EXPECT_EQ(count(dpt, {"decoder_embed", "dec_blocks", "dec_norm"}), 227668224);
  EXPECT_EQ(count(dpt, {"mask_token"}), 768);  // in the total, not in the decoder count
  EXPECT_EQ(count(dpt, {"downstream_head1"}), 20201668);
  EXPECT_EQ(count(dpt, {"downstream_head2"}), 20201668);
  EXPECT_EQ(count(dpt, {""}), 571171208);
  EXPECT_EQ(count(weight_table(load("dust3r_vitl_224_linear")), {""}), 532342784);
  // A few names and shapes straight from the checkpoint key list.
  bool found = false;
  for (const auto& w : dpt) {
    if (w.name == "downstream_head2.dpt.act_postprocess.0.1.weight") {
      EXPECT_EQ(w.shape, (Dims{96, 96, 4, 4}));
      found = true;
    }
  }
  EXPECT_TRUE(found);
}

TEST(PointmapNet, ConfigsLoadAndRejectBadValues) {
  EXPECT_EQ(load("tiny").head, HeadKind::kDpt);
  EXPECT_EQ(load("dust3r_vitl_224_linear").resize, ResizeMode::kShortSide);
  EXPECT_EQ(load("small").enc_dim, 192);
  EXPECT_THROW(core::parse_config<PointmapNetConfig>("enc_heads: 3\n", "x.yaml"), core::InputError);
  EXPECT_THROW(core::parse_config<PointmapNetConfig>("head: conv\n", "x.yaml"), core::InputError);
}

TEST(PointmapNet, AliasNames) {
  EXPECT_EQ(canonical_weight_name("downstream_head1.dpt.scratch.layer_rn.2.weight"),
            "downstream_head1.dpt.scratch.layer3_rn.weight");
  EXPECT_EQ(canonical_weight_name("enc_norm.weight"), "enc_norm.weight");
  EXPECT_EQ(canonical_weight_name("x.dpt.scratch.layer_rn.7.weight"), "x.dpt.scratch.layer_rn.7.weight");
}

TEST(PointmapNet, ForwardShapesOnOddTokenGridAndInferMatchesForward) {
  PointmapNet net(load("tiny"));
  core::Rng rng(7);
  net.init_vit(rng);
  const Tensor a = Tensor::uniform({2, 3, 48, 80}, rng, -1.0f, 1.0f);  // 3 x 5 tokens
  const Tensor b = Tensor::uniform({2, 3, 48, 80}, rng, -1.0f, 1.0f);
  PairTrace trace;
  const PairOutput out = net.forward(a, b, &trace);
  EXPECT_EQ(out.view1.pts3d.shape(), (Dims{2, 48, 80, 3}));
  EXPECT_EQ(out.view2.conf.shape(), (Dims{2, 48, 80}));
  EXPECT_EQ(trace.enc1.shape(), (Dims{2, 15, 64}));
  EXPECT_EQ(trace.dec2.size(), 2u);
  EXPECT_EQ(trace.head1.shape(), (Dims{2, 4, 48, 80}));
  const PairOutput lean = net.infer(a, b);
  EXPECT_EQ(lean.view2.pts3d.to_vector(), out.view2.pts3d.to_vector());
  EXPECT_EQ(lean.view1.conf.to_vector(), out.view1.conf.to_vector());
  for (float c : out.view1.conf.to_vector()) ASSERT_GE(c, 1.0f);
  // The two views go through separate decoder stacks and heads: the same image twice gives
  // different outputs per view.
  const PairOutput same = net.infer(a, a);
  EXPECT_NE(same.view1.pts3d.to_vector(), same.view2.pts3d.to_vector());
  // Different sizes per view are accepted.
  const PairOutput mixed = net.infer(a, Tensor::uniform({2, 3, 64, 32}, rng, -1.0f, 1.0f));
  EXPECT_EQ(mixed.view2.pts3d.shape(), (Dims{2, 64, 32, 3}));
  EXPECT_THROW(net.infer(Tensor::zeros({1, 3, 40, 80}), Tensor::zeros({1, 3, 40, 80})), ShapeError);
}

TEST(PointmapNet, LinearHeadPixelShuffle) {
  PointmapNetConfig c = load("tiny");
  c.head = HeadKind::kLinear;
  PointmapNet net(c);
  core::Rng rng(3);
  net.init_vit(rng);
  const PairOutput out = net.infer(Tensor::zeros({1, 3, 32, 48}), Tensor::zeros({1, 3, 32, 48}));
  EXPECT_EQ(out.view1.pts3d.shape(), (Dims{1, 32, 48, 3}));
}

TEST(PointmapNet, PostprocessExpm1DistanceAndConf) {
  // raw (3, 0, 4, c): direction (0.6, 0, 0.8), distance expm1(5); conf = 1 + exp(c).
  const Tensor raw = Tensor::from_vector({1, 4, 1, 2}, {3, 0, 0, 0, 4, 0, 0.5f, -2});
  const ViewOutput v = PointmapNet::postprocess(raw);
  const auto p = v.pts3d.to_vector();
  EXPECT_NEAR(p[0], 0.6 * std::expm1(5.0), 1e-3);
  EXPECT_NEAR(p[2], 0.8 * std::expm1(5.0), 1e-3);
  EXPECT_EQ(p[3], 0.0f);  // zero vector stays zero
  EXPECT_NEAR(v.conf.to_vector()[0], 1 + std::exp(0.5), 1e-5);
  EXPECT_NEAR(v.conf.to_vector()[1], 1 + std::exp(-2.0), 1e-6);
}

// Loss and parameter gradients of one training step, and the peak of pool bytes in use.
struct StepResult {
  float loss = 0.0f;
  std::vector<std::vector<float>> grads;
  int64_t peak_bytes = 0;
};
StepResult train_step(PointmapNet& net, const Tensor& img1, const Tensor& img2) {
  for (Tensor t : net.parameters()) t.zero_grad();
  BufferPool::instance().reset_peak();
  const int64_t before = BufferPool::instance().stats().bytes_in_use;
  const PairOutput out = net.forward(img1, img2);
  const Tensor loss = add(mean(mul(out.view1.conf, norm(out.view1.pts3d, {3}))), mean(out.view2.pts3d));
  loss.backward();
  StepResult r;
  r.loss = loss.item();
  r.peak_bytes = BufferPool::instance().stats().peak_bytes_in_use - before;
  for (const Tensor& t : net.parameters()) r.grads.push_back(t.grad().defined() ? t.grad().to_vector() : std::vector<float>{});
  return r;
}

// One step without, then one with activation recomputation, on a freshly initialised net.
std::pair<StepResult, StepResult> without_and_with_recompute(const PointmapNetConfig& config, const Dims& image,
                                                             core::Rng& rng) {
  PointmapNet net(config);
  net.init_vit(rng);
  net.set_requires_grad(true);
  const Tensor img1 = Tensor::uniform(image, rng, -1.0f, 1.0f);
  const Tensor img2 = Tensor::uniform(image, rng, -1.0f, 1.0f);
  const StepResult plain = train_step(net, img1, img2);
  net.set_recompute(true);
  StepResult again = train_step(net, img1, img2);
  EXPECT_EQ(again.loss, plain.loss);
  return {plain, std::move(again)};
}

TEST(PointmapNet, ActivationRecomputationGivesTheSameGradientsInLessMemory) {
  core::Rng rng(21);
  const std::vector<WeightSpec> table = weight_table(load("tiny"));
  const auto [plain, again] = without_and_with_recompute(load("tiny"), {2, 3, 64, 96}, rng);
  ASSERT_EQ(again.grads.size(), plain.grads.size());
  size_t with_grad = 0;
  for (size_t i = 0; i < plain.grads.size(); ++i) {
    ASSERT_EQ(again.grads[i].size(), plain.grads[i].size()) << table[i].name;
    with_grad += plain.grads[i].empty() ? 0 : 1;
    for (size_t k = 0; k < plain.grads[i].size(); ++k)
      ASSERT_NEAR(again.grads[i][k], plain.grads[i][k], 1e-6f * (1.0f + std::fabs(plain.grads[i][k])))
          << table[i].name << " element " << k;
  }
  EXPECT_GT(with_grad, plain.grads.size() / 2);
  EXPECT_LT(again.peak_bytes, plain.peak_bytes) << plain.peak_bytes << " vs " << again.peak_bytes;

  // With the linear head the blocks' activations dominate: recomputation keeps far fewer.
  PointmapNetConfig lc = load("tiny");
  lc.head = HeadKind::kLinear;
  const auto [lplain, lagain] = without_and_with_recompute(lc, {1, 3, 192, 256}, rng);
  EXPECT_LT(lagain.peak_bytes, lplain.peak_bytes * 13 / 20) << lplain.peak_bytes << " vs " << lagain.peak_bytes;
}

TEST(PointmapNet, SafetensorsRoundTripAndAliases) {
  PointmapNet net(load("tiny"));
  core::Rng rng(11);
  net.init_vit(rng);
  const core::fs::path path = temp_path("tiny.safetensors");
  save_safetensors(net, path);
  PointmapNet back(load("tiny"));
  load_weights(back, path);
  for (const auto& w : net.table()) ASSERT_EQ(back.param(w.name).to_vector(), net.param(w.name).to_vector()) << w.name;

  // The same tensors with the DPT convs under their layer_rn.N alias load too.
  core::SafetensorsWriter alias;
  std::vector<std::vector<float>> keep;
  for (const auto& w : net.table()) {
    keep.push_back(net.param(w.name).to_vector());
    std::string name = w.name;
    const size_t at = name.find(".dpt.scratch.layer4_rn.");
    if (at != std::string::npos) name = name.substr(0, at) + ".dpt.scratch.layer_rn.3.weight";
    alias.add<float>(name, w.shape.to_vector(), std::span<const float>(keep.back()));
  }
  const core::fs::path apath = temp_path("alias.safetensors");
  alias.write(apath);
  PointmapNet from_alias(load("tiny"));
  load_safetensors(from_alias, apath);
  const std::string l4 = "downstream_head1.dpt.scratch.layer4_rn.weight";
  EXPECT_EQ(from_alias.param(l4).to_vector(), net.param(l4).to_vector());
}

// The model config a file carries sizes the network built before its weights are read: a
// few-KB file whose metadata asks for a huge network is refused first (it took 3.2 GB).
TEST(PointmapNet, ModelConfigMetadataMustMatchTheFilesTensors) {
  const std::string yaml = core::read_file_text(source_dir() / "configs/model/host3r_tiny.yaml");
  PointmapNet net(core::parse_config<PointmapNetConfig>(yaml, "tiny"));
  core::Rng rng(3);
  net.init_vit(rng);
  std::vector<std::vector<float>> keep;
  core::SafetensorsWriter full;
  for (const auto& w : net.table()) {
    keep.push_back(net.param(w.name).to_vector());
    full.add<float>(w.name, w.shape.to_vector(), std::span<const float>(keep.back()));
  }
  full.set_metadata(kModelConfigMetadataKey, yaml);
  full.write(temp_path("with_config.safetensors"));
  EXPECT_EQ(read_model_config_metadata(temp_path("with_config.safetensors"))->enc_dim, 128);

  const size_t at = yaml.find("enc_dim: 128");
  ASSERT_NE(at, std::string::npos);
  std::string big = yaml;
  big.replace(at, 12, "enc_dim: 4096");
  core::SafetensorsWriter stripped;
  const std::vector<float> one = {1.f};
  stripped.add<float>("mask_token", {1}, std::span<const float>(one));
  stripped.set_metadata(kModelConfigMetadataKey, big);
  const core::fs::path path = temp_path("config_only.safetensors");
  stripped.write(path);
  EXPECT_TRUE(core::testing::throws_input_error([&] { read_model_config_metadata(path); },
                                                {path.string(), "enc_dim 4096", "holds 1 tensor elements"}));
}

TEST(PointmapNet, MismatchedFileReportsEveryProblemAtOnce) {
  PointmapNet net(load("tiny"));
  core::SafetensorsWriter w;
  std::vector<std::vector<float>> keep;
  for (const auto& spec : net.table()) {
    if (spec.name == "enc_norm.bias") continue;  // missing
    std::vector<int64_t> shape = spec.shape.to_vector();
    if (spec.name == "decoder_embed.weight") shape = {64, 32};  // wrong shape
    keep.emplace_back(static_cast<size_t>(Dims(shape).numel()), 0.5f);
    w.add<float>(spec.name, shape, std::span<const float>(keep.back()));
  }
  keep.emplace_back(3, 0.0f);
  w.add<float>("pos_embed", {3}, std::span<const float>(keep.back()));  // unexpected
  const core::fs::path path = temp_path("bad.safetensors");
  w.write(path);
  try {
    load_safetensors(net, path);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("missing tensor 'enc_norm.bias' [64]"), std::string::npos) << m;
    EXPECT_NE(m.find("tensor 'decoder_embed.weight' has shape [64, 32], expected [64, 64]"), std::string::npos) << m;
    EXPECT_NE(m.find("unexpected tensor 'pos_embed' [3]"), std::string::npos) << m;
    EXPECT_NE(m.find("3 problems"), std::string::npos) << m;
  }
  // Nothing was assigned.
  EXPECT_EQ(net.param("enc_norm.weight").to_vector(), std::vector<float>(64, 0.0f));
}

// Matching head (MASt3R "catmlp+dpt"): names and shapes of the official layout, one unit
// descriptor and a positive confidence per pixel, gradients into both heads and the trunk.
TEST(PointmapNet, MatchingHeadLayoutOutputsAndGradients) {
  PointmapNetConfig c = load("tiny");
  c.desc_dim = 6;
  c.desc_mlp_ratio = 2;
  PointmapNet net(c);
  const int64_t in = c.enc_dim + c.dec_dim;
  EXPECT_EQ(net.param("downstream_head1.head_local_features.fc1.weight").shape(), (Dims{2 * in, in}));
  EXPECT_EQ(net.param("downstream_head2.head_local_features.fc2.weight").shape(), (Dims{7 * 16 * 16, 2 * in}));
  EXPECT_EQ(net.param("downstream_head2.head_local_features.fc2.bias").shape(), (Dims{7 * 16 * 16}));
  EXPECT_EQ(net.num_parameters() - PointmapNet(load("tiny")).num_parameters(),
            2 * (2 * in * in + 2 * in + 7 * 256 * 2 * in + 7 * 256));
  core::Rng rng(5);
  net.init_vit(rng);
  net.set_requires_grad(true);
  const Tensor a = Tensor::uniform({2, 3, 32, 48}, rng, -1.0f, 1.0f), b = Tensor::uniform({2, 3, 32, 48}, rng, -1.0f, 1.0f);
  PairTrace trace;
  const PairOutput out = net.forward(a, b, &trace);
  ASSERT_TRUE(out.view1.desc.defined() && out.view2.desc_conf.defined());
  EXPECT_EQ(out.view2.desc.shape(), (Dims{2, 32, 48, 6}));
  EXPECT_EQ(out.view1.desc_conf.shape(), (Dims{2, 32, 48}));
  EXPECT_EQ(trace.local1.shape(), (Dims{2, 7, 32, 48}));
  const std::vector<float> d = out.view1.desc.contiguous().to_vector();
  for (size_t p = 0; p < d.size(); p += 6) {
    double n = 0;
    for (int k = 0; k < 6; ++k) n += double(d[p + size_t(k)]) * d[p + size_t(k)];
    ASSERT_NEAR(n, 1.0, 1e-5);
  }
  const std::vector<float> raw = trace.local1.contiguous().to_vector();
  const std::vector<float> conf = out.view1.desc_conf.to_vector();
  // Channel 6 of the raw map is the confidence's exponent (pixel 0 of item 0).
  EXPECT_NEAR(conf[0], std::exp(raw[size_t(6 * 32 * 48)]), 1e-5 * conf[0]);
  nn::add(nn::sum(nn::mul(out.view1.desc, out.view2.desc)), nn::sum(out.view2.desc_conf)).backward();
  for (const char* name : {"downstream_head1.head_local_features.fc2.weight",
                           "downstream_head2.head_local_features.fc1.weight", "enc_blocks.0.attn.qkv.weight"}) {
    double g = 0;
    for (float x : net.param(name).grad().to_vector()) g += std::abs(x);
    EXPECT_GT(g, 0.0) << name;
  }
  // Without a descriptor confidence: d channels only.
  c.desc_conf = false;
  PointmapNet plain(c);
  plain.init_vit(rng);
  const PairOutput p = plain.infer(a, b);
  EXPECT_EQ(p.view1.desc.shape(), (Dims{2, 32, 48, 6}));
  EXPECT_FALSE(p.view1.desc_conf.defined());
  EXPECT_EQ(plain.param("downstream_head1.head_local_features.fc2.weight").shape(), (Dims{6 * 256, 2 * in}));
  // desc_subgrid 1: one descriptor per token, bilinearly upsampled to the pixels.
  c.desc_conf = true;
  c.desc_subgrid = 1;
  PointmapNet coarse(c);
  EXPECT_EQ(coarse.param("downstream_head1.head_local_features.fc2.weight").shape(), (Dims{7, 2 * in}));
  coarse.init_vit(rng);
  const PairOutput co = coarse.infer(a, b);
  EXPECT_EQ(co.view2.desc.shape(), (Dims{2, 32, 48, 6}));
  EXPECT_EQ(co.view2.desc_conf.shape(), (Dims{2, 32, 48}));
  c.desc_subgrid = 3;  // does not divide 16
  EXPECT_THROW(c.check(), core::InputError);
  c.desc_subgrid = 0;
  c.desc_dim = -1;
  EXPECT_THROW(c.check(), core::InputError);
}

// A DUSt3R file loads into a model with a matching head only when asked, leaving the head.
TEST(PointmapNet, FileWithoutMatchingHeadLoadsWhenAllowed) {
  PointmapNet dust3r(load("tiny"));
  core::Rng rng(2);
  dust3r.init_vit(rng);
  const core::fs::path path = temp_path("no_head.safetensors");
  save_safetensors(dust3r, path);
  PointmapNetConfig c = load("tiny");
  c.desc_dim = 4;
  PointmapNet net(c);
  net.init_vit(rng);
  const std::vector<float> head_before = net.param("downstream_head1.head_local_features.fc1.weight").to_vector();
  try {
    load_weights(net, path);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing tensor 'downstream_head2.head_local_features.fc2.bias'"),
              std::string::npos)
        << e.what();
  }
  const std::vector<std::string> left = load_weights(net, path, LoadOptions{true});
  EXPECT_EQ(left.size(), 8u);
  EXPECT_EQ(net.param("downstream_head1.head_local_features.fc1.weight").to_vector(), head_before);
  EXPECT_EQ(net.param("enc_norm.weight").to_vector(), dust3r.param("enc_norm.weight").to_vector());
  // A save of the model with the head round-trips strictly.
  const core::fs::path with_head = temp_path("with_head.safetensors");
  save_safetensors(net, with_head);
  PointmapNet back(c);
  EXPECT_TRUE(load_weights(back, with_head).empty());
  EXPECT_EQ(back.param("downstream_head2.head_local_features.fc2.weight").to_vector(),
            net.param("downstream_head2.head_local_features.fc2.weight").to_vector());
}

TEST(Preprocess, CropRulesOf512And224Models) {
  core::ImageU8 img(640, 480, 3, 100);
  const PointmapNetConfig c512 = load("dust3r_vitl_512_dpt");
  core::ImageU8 a = prepare_image(img, c512);
  EXPECT_EQ(a.width, 512);
  EXPECT_EQ(a.height, 384);
  // A constant image stays constant through the Lanczos resize.
  for (uint8_t v : a.data) ASSERT_EQ(v, 100);
  core::ImageU8 b = prepare_image(core::ImageU8(1000, 700, 3, 9), c512);  // 512 x 358 -> 512 x 352
  EXPECT_EQ(b.width, 512);
  EXPECT_EQ(b.height, 352);
  core::ImageU8 sq = prepare_image(core::ImageU8(300, 300, 3, 9), c512);  // square -> 4:3
  EXPECT_EQ(sq.width, 512);
  EXPECT_EQ(sq.height, 384);
  core::ImageU8 c = prepare_image(img, load("dust3r_vitl_224_linear"));
  EXPECT_EQ(c.width, 224);
  EXPECT_EQ(c.height, 224);
  const Tensor t = image_to_tensor(a);
  EXPECT_EQ(t.shape(), (Dims{1, 3, 384, 512}));
  EXPECT_NEAR(t.to_vector()[0], 100 / 255.0 * 2 - 1, 1e-6);
}

TEST(Preprocess, GeometryIsWhatPrepareImageDoes) {
  // Every rule (long side with its 4:3 square case, short side) on odd and even sizes: the
  // geometry's crop is the prepared image's size, and a marker pixel lands where it says.
  for (const char* name : {"dust3r_vitl_512_dpt", "dust3r_vitl_224_linear"}) {
    const PointmapNetConfig config = load(name);
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{640, 480}, {1000, 700}, {300, 300}, {333, 517}}) {
      const PrepareGeometry g = prepare_geometry(w, h, config);
      core::ImageU8 img(w, h, 3, 0);
      const core::ImageU8 out = prepare_image(img, config);
      EXPECT_EQ(out.width, g.width) << name << " " << w << "x" << h;
      EXPECT_EQ(out.height, g.height) << name << " " << w << "x" << h;
      EXPECT_EQ(std::max(g.resized_width, g.resized_height),
                config.resize == ResizeMode::kLongSide ? config.image_size : std::max(g.resized_width, g.resized_height));
      EXPECT_EQ(std::min(g.resized_width, g.resized_height),
                config.resize == ResizeMode::kShortSide ? config.image_size : std::min(g.resized_width, g.resized_height));
      EXPECT_EQ(g.left, g.resized_width / 2 - g.width / 2);
      EXPECT_EQ(g.top, g.resized_height / 2 - g.height / 2);
      EXPECT_EQ(g.width % config.patch_size, 0);
      EXPECT_EQ(g.height % config.patch_size, 0);
      // A white block around the input pixel that maps to output (g.width / 3, g.height / 3).
      const double sx = double(w) / g.resized_width, sy = double(h) / g.resized_height;
      const int ox = g.width / 3, oy = g.height / 3;
      const int ix = int((ox + g.left + 0.5) * sx), iy = int((oy + g.top + 0.5) * sy);
      for (int y = std::max(0, iy - 8); y < std::min(h, iy + 9); ++y)
        for (int x = std::max(0, ix - 8); x < std::min(w, ix + 9); ++x)
          for (int c = 0; c < 3; ++c) img.at(x, y, c) = 255;
      EXPECT_GT(prepare_image(img, config).at(ox, oy, 0), 200) << name << " " << w << "x" << h;
    }
  }
  EXPECT_THROW(prepare_geometry(1000, 10, load("dust3r_vitl_512_dpt")), core::InputError);  // 512 x 5
  EXPECT_THROW(prepare_geometry(0, 3, load("dust3r_vitl_512_dpt")), core::InputError);
}

TEST(Preprocess, ResizeKeepsAnEdgeSharpWhereItShould) {
  // A left/right split image, halved: the interior pixels keep their values, the boundary
  // column lies between them (Lanczos overshoot is clamped to [0, 255]).
  core::ImageU8 img(64, 8, 1, 0);
  for (int y = 0; y < 8; ++y)
    for (int x = 32; x < 64; ++x) img.at(x, y) = 200;
  const core::ImageU8 r = resize_image(img, 32, 4, ResampleFilter::kLanczos3);
  EXPECT_EQ(r.at(2, 1), 0);
  EXPECT_EQ(r.at(29, 2), 200);
  EXPECT_GT(r.at(16, 0), r.at(15, 0));
}


// grow_decoder: the grown model computes the same function (bit-identical outputs: the new blocks
// add exact zeros), the layout keeps the head's levels, new blocks learn (their zeroed residual
// outputs get gradients), and a depth whose levels cannot hold the original blocks is refused.
void randomise_biases(const PointmapNet& net, core::Rng& rng) {
  for (const WeightSpec& w : net.table())
    if (w.name.find("bias") != std::string::npos) {
      const Tensor& t = net.param(w.name);
      for (int64_t i = 0; i < t.numel(); ++i) t.data()[i] = float(rng.uniform(-0.1, 0.1));
    }
}

TEST(GrowDecoder, SameFunctionKeptLevelsAndTrainableNewBlocks) {
  for (const auto& [name, depth] : std::vector<std::pair<std::string, int64_t>>{{"tiny", 4}, {"host3r_tiny", 8}}) {
    PointmapNet net(load(name));
    core::Rng rng(3);
    net.init_vit(rng);
    randomise_biases(net, rng);  // init_vit zeroes biases; give every tensor values
    const PointmapNet grown = grow_decoder(net, depth);
    EXPECT_EQ(grown.config().dec_depth, depth);
    const Tensor a = Tensor::uniform({1, 3, 48, 64}, rng, -1.0f, 1.0f), b = Tensor::uniform({1, 3, 48, 64}, rng, -1.0f, 1.0f);
    const PairOutput x = net.infer(a, b), y = grown.infer(a, b);
    EXPECT_EQ(x.view1.pts3d.to_vector(), y.view1.pts3d.to_vector()) << name;
    EXPECT_EQ(x.view2.pts3d.to_vector(), y.view2.pts3d.to_vector()) << name;
    EXPECT_EQ(x.view2.conf.to_vector(), y.view2.conf.to_vector()) << name;
    // Every hooked level of the grown model is the original's level.
    PairTrace tx, ty;
    net.forward(a, b, &tx);
    grown.forward(a, b, &ty);
    const auto hx = net.config().dpt_hooks(), hy = grown.config().dpt_hooks();
    for (int k = 1; k < 3; ++k)
      EXPECT_EQ(tx.dec2[size_t(hx[k] - 1)].to_vector(), ty.dec2[size_t(hy[k] - 1)].to_vector()) << name << " hook " << k;
  }
  // host3r_tiny 4 -> 8: originals 0 1 | 2 | 3, identities after each.
  const std::vector<GrownBlock> l = grown_decoder_layout(load("host3r_tiny"), 8);
  std::vector<int64_t> src;
  std::vector<bool> id;
  for (const GrownBlock& g : l) {
    src.push_back(g.source);
    id.push_back(g.identity);
  }
  EXPECT_EQ(src, (std::vector<int64_t>{0, 1, 1, 1, 2, 2, 3, 3}));
  EXPECT_EQ(id, (std::vector<bool>{false, false, true, true, false, true, false, true}));
  // New blocks get gradients through their zeroed output projections.
  PointmapNet net(load("tiny"));
  core::Rng rng(5);
  net.init_vit(rng);
  PointmapNet grown = grow_decoder(net, 4);
  grown.set_requires_grad(true);
  const Tensor a = Tensor::uniform({1, 3, 32, 48}, rng, -1.0f, 1.0f);
  const PairOutput o = grown.forward(a, a);
  sum(add(o.view1.pts3d, o.view2.pts3d)).backward();
  double g = 0;
  for (const float v : grown.param("dec_blocks2.1.mlp.fc2.weight").grad().to_vector()) g += std::abs(v);
  EXPECT_GT(g, 0.0);
  EXPECT_EQ(grown.param("dec_blocks2.1.mlp.fc2.weight").to_vector(),
            std::vector<float>(size_t(grown.param("dec_blocks2.1.mlp.fc2.weight").numel()), 0.0f));
  // A shallower depth is refused.
  EXPECT_TRUE(core::testing::throws_input_error([&] { grown_decoder_layout(load("host3r_tiny"), 2); }, {"shallower"}));
}

// model key conv_stem / add_conv_stem (host3r convert --add-conv-stem): a stem beside the patch
// projection that starts as the same function, learns through its zero output convolution, and
// survives the config round trip; bad widths and a second stem are refused.
TEST(ConvStem, SameFunctionTrainableAndChecked) {
  PointmapNet net(load("tiny"));
  core::Rng rng(7);
  net.init_vit(rng);
  randomise_biases(net, rng);  // init_vit zeroes biases; give every tensor values
  PointmapNet stem = add_conv_stem(net, {4, 8, 16, 32}, 3);
  EXPECT_EQ(stem.config().conv_stem, (std::vector<int64_t>{4, 8, 16, 32}));
  EXPECT_EQ(stem.num_parameters() - net.num_parameters(),
            (4 * 3 * 9 + 4) + (8 * 4 * 9 + 8) + (16 * 8 * 9 + 16) + (32 * 16 * 9 + 32) + (64 * 32 + 64));
  const Tensor a = Tensor::uniform({1, 3, 48, 64}, rng, -1.0f, 1.0f), b = Tensor::uniform({1, 3, 48, 64}, rng, -1.0f, 1.0f);
  const PairOutput x = net.infer(a, b), y = stem.infer(a, b);
  EXPECT_EQ(x.view1.pts3d.to_vector(), y.view1.pts3d.to_vector());
  EXPECT_EQ(x.view2.pts3d.to_vector(), y.view2.pts3d.to_vector());
  EXPECT_EQ(x.view2.conf.to_vector(), y.view2.conf.to_vector());

  // Gradients reach the zero output convolution (and, once it is non-zero, the 3x3 stem).
  stem.set_requires_grad(true);
  sum(add(stem.forward(a, b).view1.pts3d, stem.forward(a, b).view2.pts3d)).backward();
  const Tensor& out_w = stem.param("patch_embed.stem_out.weight");
  double g = 0;
  for (const float v : out_w.grad().to_vector()) g += std::abs(v);
  ASSERT_GT(g, 0.0);
  {
    const std::vector<float> grad = out_w.grad().to_vector();
    for (size_t i = 0; i < grad.size(); ++i) out_w.data()[i] -= 0.1f * grad[i];
  }
  for (Tensor t : stem.parameters()) t.zero_grad();  // handles: the parameters themselves
  const PairOutput moved = stem.forward(a, b);
  EXPECT_NE(moved.view1.pts3d.to_vector(), x.view1.pts3d.to_vector());
  sum(moved.view1.pts3d).backward();
  double g0 = 0;
  for (const float v : stem.param("patch_embed.stem.0.weight").grad().to_vector()) g0 += std::abs(v);
  EXPECT_GT(g0, 0.0);

  // Fresh initialisation: the output convolution at zero, the 3x3 convolutions not.
  PointmapNet fresh(stem.config());
  core::Rng rng2(1);
  fresh.init_vit(rng2);
  for (const float v : fresh.param("patch_embed.stem_out.weight").to_vector()) ASSERT_EQ(v, 0.0f);
  double s1 = 0;
  for (const float v : fresh.param("patch_embed.stem.1.weight").to_vector()) s1 += std::abs(v);
  EXPECT_GT(s1, 0.0);

  // The key round-trips through the YAML the model files carry.
  const std::string yaml = core::config_to_yaml(stem.config());
  const core::fs::path file = temp_path("conv_stem.yaml");
  core::write_file_atomic(file, std::string_view(yaml));
  EXPECT_EQ(core::load_config<PointmapNetConfig>(file).conv_stem, (std::vector<int64_t>{4, 8, 16, 32}));
  core::fs::remove(file);

  // 2^3 != patch 16; a width of 0; a model that already has a stem.
  EXPECT_TRUE(core::testing::throws_input_error([&] { add_conv_stem(net, {4, 8, 16}, 0); }, {"conv_stem", "16"}));
  EXPECT_TRUE(core::testing::throws_input_error([&] { add_conv_stem(net, {4, 0, 16, 32}, 0); }, {"conv_stem"}));
  EXPECT_TRUE(core::testing::throws_input_error([&] { add_conv_stem(stem, {4, 8, 16, 32}, 0); }, {"already"}));
}

}  // namespace
}  // namespace host3r::nn
