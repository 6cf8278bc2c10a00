#include <gtest/gtest.h>

#include "core/io/config.h"
#include "core/util/check.h"
#include "datagen/mv_generate.h"
#include "datagen/mv_obman_options.h"

namespace host3r::datagen {
namespace {

std::string source_file(const char* rel) { return std::string(HOST3R_TEST_SOURCE_DIR) + "/" + rel; }

TEST(MvObmanConfig, ShippedConfigsLoadAndRoundTrip) {
  for (const char* f : {"configs/datagen/mv_obman.yaml", "configs/datagen/mv_obman_small.yaml",
                        "configs/datagen/mv_obman_cpu.yaml", "configs/datagen/mv_obman_cpu_mixed.yaml"}) {
    const auto o = core::load_config<MvObmanOptions>(source_file(f));
    const auto back = core::parse_config<MvObmanOptions>(core::config_to_yaml(o), "round trip");
    EXPECT_EQ(core::config_to_yaml(back), core::config_to_yaml(o)) << f;
  }
  const auto full = core::load_config<MvObmanOptions>(source_file("configs/datagen/mv_obman.yaml"));
  // The shipped file states the defaults of the options struct.
  MvObmanOptions defaults;
  defaults.scenes = full.scenes;
  EXPECT_EQ(core::config_to_yaml(full), core::config_to_yaml(defaults));
  EXPECT_EQ(full.intrinsics.resolutions.front(), (std::array<int, 2>{512, 384}));
}

TEST(MvObmanConfig, UnknownKeyIsNamed) {
  try {
    core::parse_config<MvObmanOptions>("cameras:\n  views_per_scene: 4\n  azimut_deg: [0, 90]\n", "bad.yaml");
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.azimut_deg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
  }
}

TEST(MvObmanConfig, InvalidRangesAreErrors) {
  EXPECT_THROW(core::parse_config<MvObmanOptions>("cameras:\n  distance_m: [0.9, 0.3]\n", "x"), core::InputError);
  EXPECT_THROW(core::parse_config<MvObmanOptions>("intrinsics:\n  resolutions: []\n", "x"), core::InputError);
  EXPECT_THROW(core::parse_config<MvObmanOptions>("objects:\n  categories: [teapot]\n", "x"), core::InputError);
  EXPECT_THROW(core::parse_config<MvObmanOptions>("storage:\n  deflate_level: 12\n", "x"), core::InputError);
  EXPECT_THROW(core::parse_config<MvObmanOptions>("hand_shape:\n  scale: [1.2, 0.8]\n", "x"), core::InputError);
  EXPECT_THROW(core::parse_config<MvObmanOptions>("hand_shape:\n  mano_beta_std: -1\n", "x"), core::InputError);
  EXPECT_THROW(core::parse_config<MvObmanOptions>("appearance:\n  texture_size: 8\n", "x"), core::InputError);
  EXPECT_THROW(core::parse_config<MvObmanOptions>("appearance:\n  skin_detail: 0.9\n", "x"), core::InputError);
  try {
    core::parse_config<MvObmanOptions>("appearance:\n  texture_style: plaid\n", "x");
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'plaid'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("product"), std::string::npos) << e.what();
  }
}

TEST(MvObmanConfig, ShowmeSequenceConfigLoads) {
  const auto o = core::load_config<MvObmanOptions>(source_file("configs/demo/sequence_showme.yaml"));
  EXPECT_EQ(o.sequence.resolution, (std::array<int, 2>{1280, 720}));
  EXPECT_EQ(o.appearance.texture_style, "product");
  EXPECT_GT(o.appearance.skin_detail, 0);
}

TEST(MvObmanConfig, ShardSpec) {
  int i = -1, n = -1;
  parse_shard_spec("2/5", i, n);
  EXPECT_EQ(i, 2);
  EXPECT_EQ(n, 5);
  EXPECT_THROW(parse_shard_spec("5/5", i, n), core::InputError);
  EXPECT_THROW(parse_shard_spec("1-4", i, n), core::InputError);
  EXPECT_THROW(parse_shard_spec("1/4x", i, n), core::InputError);
}

}  // namespace
}  // namespace host3r::datagen
