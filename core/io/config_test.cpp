#include "core/io/config.h"

#include <gtest/gtest.h>

#include "core/io/io_test_util.h"

namespace host3r::core {
namespace {

using testing::TempDir;
using testing::throws_input_error;

enum class Fusion { kVisualHull, kTsdf };
constexpr std::pair<Fusion, std::string_view> kFusionNames[] = {{Fusion::kVisualHull, "visual_hull"},
                                                                {Fusion::kTsdf, "tsdf"}};
std::span<const std::pair<Fusion, std::string_view>> config_enum_table(Fusion) { return kFusionNames; }

struct CameraOptions {
  double fov_deg = 60.0;
  std::array<int, 2> size = {512, 384};
  template <typename V>
  void visit(V& v) {
    v("fov_deg", fov_deg, "horizontal field of view, degrees");
    v("size", size, "width, height");
  }
  void check() const {
    if (!(fov_deg > 0 && fov_deg < 180)) throw_input_error("fov_deg must be in (0, 180), got {}", fov_deg);
  }
};

struct RunOptions {
  std::string name = "default";
  int num_frames = 10;
  uint32_t seed = 7;
  bool verbose = false;
  float scale = 1.5f;
  std::vector<double> thresholds = {0.5, 1.0};
  std::pair<int, int> range = {0, 100};
  std::optional<double> focal;
  Fusion fusion = Fusion::kTsdf;
  CameraOptions camera;
  std::vector<CameraOptions> extra_cameras;
  std::map<std::string, int> weights = {{"a", 1}};
  template <typename V>
  void visit(V& v) {
    v("name", name, "run name");
    v("num_frames", num_frames);
    v("seed", seed);
    v("verbose", verbose);
    v("scale", scale);
    v("thresholds", thresholds);
    v("range", range);
    v("focal", focal);
    v("fusion", fusion);
    v("camera", camera);
    v("extra_cameras", extra_cameras);
    v("weights", weights);
  }
  void check() const {
    if (num_frames <= 0) throw_input_error("num_frames must be positive, got {}", num_frames);
  }
};

TEST(Config, DefaultsAndOverridesFromYaml) {
  const auto o = parse_config<RunOptions>(R"(
name: test
num_frames: 3
thresholds: [0.1, 0.2, 0.3]
range: [5, 6]
focal: 500.5
fusion: visual_hull
camera:
  fov_deg: 45
extra_cameras:
  - {fov_deg: 30, size: [64, 48]}
weights: {x: 2, y: 3}
)",
                                          "run.yaml");
  EXPECT_EQ(o.name, "test");
  EXPECT_EQ(o.num_frames, 3);
  EXPECT_EQ(o.seed, 7u);  // default kept
  EXPECT_EQ(o.thresholds, (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(o.range, (std::pair<int, int>{5, 6}));
  EXPECT_EQ(o.focal, 500.5);
  EXPECT_EQ(o.fusion, Fusion::kVisualHull);
  EXPECT_EQ(o.camera.fov_deg, 45);
  EXPECT_EQ(o.camera.size, (std::array<int, 2>{512, 384}));
  ASSERT_EQ(o.extra_cameras.size(), 1u);
  EXPECT_EQ(o.extra_cameras[0].size, (std::array<int, 2>{64, 48}));
  EXPECT_EQ(o.weights, (std::map<std::string, int>{{"x", 2}, {"y", 3}}));
  const auto empty = parse_config<RunOptions>("", "empty.yaml");
  EXPECT_EQ(empty.name, "default");
}

TEST(Config, WriteReadRoundTripIsExact) {
  TempDir dir("config");
  RunOptions o;
  o.name = "true";  // a string that looks like a bool stays a string
  o.scale = 0.1f;
  o.thresholds = {1.0 / 3.0, 1e-300, -0.0};
  o.focal = 123.456;
  o.extra_cameras.resize(2);
  o.extra_cameras[1].fov_deg = 12.5;
  o.fusion = Fusion::kVisualHull;
  save_config(dir / "resolved.yaml", o);
  const auto text = read_file_text(dir / "resolved.yaml");
  EXPECT_NE(text.find("# horizontal field of view, degrees"), std::string::npos) << text;
  const auto back = load_config<RunOptions>(dir / "resolved.yaml");
  EXPECT_EQ(back.name, "true");
  EXPECT_EQ(back.scale, 0.1f);
  EXPECT_EQ(back.thresholds, o.thresholds);
  EXPECT_EQ(back.focal, o.focal);
  EXPECT_EQ(back.extra_cameras.size(), 2u);
  EXPECT_EQ(back.extra_cameras[1].fov_deg, 12.5);
  EXPECT_EQ(back.fusion, Fusion::kVisualHull);
  EXPECT_EQ(config_to_yaml(back), text);
  RunOptions none;
  EXPECT_FALSE(parse_config<RunOptions>(config_to_yaml(none), "x").focal.has_value());
}

TEST(Config, ErrorsNameKeyFileAndExpectation) {
  const auto parse = [](const std::string& yaml) { return [yaml] { parse_config<RunOptions>(yaml, "cfg.yaml"); }; };
  EXPECT_TRUE(throws_input_error(parse("num_frame: 3\n"),
                                 {"cfg.yaml:1", "key 'num_frame'", "unknown key", "known keys: name, num_frames, seed"}));
  EXPECT_TRUE(throws_input_error(parse("camera:\n  fov: 3\n"),
                                 {"cfg.yaml:2", "key 'camera.fov'", "unknown key", "of 'camera'", "fov_deg, size"}));
  EXPECT_TRUE(throws_input_error(parse("num_frames: abc\n"), {"cfg.yaml:1", "'num_frames'", "expected an integer, got 'abc'"}));
  EXPECT_TRUE(throws_input_error(parse("num_frames: 2.5\n"), {"expected an integer, got '2.5'"}));
  EXPECT_TRUE(throws_input_error(parse("seed: -1\n"), {"'seed'", "non-negative integer"}));
  EXPECT_TRUE(throws_input_error(parse("num_frames: 99999999999\n"), {"'num_frames'", "out of range"}));
  EXPECT_TRUE(throws_input_error(parse("scale: [1]\n"), {"'scale'", "expected a number, got a sequence"}));
  EXPECT_TRUE(throws_input_error(parse("verbose: maybe\n"), {"'verbose'", "expected true or false"}));
  EXPECT_TRUE(throws_input_error(parse("thresholds: [1, x]\n"), {"'thresholds[1]'", "expected a number, got 'x'"}));
  EXPECT_TRUE(throws_input_error(parse("camera: {size: [1, 2, 3]}\n"), {"'camera.size'", "expected 2 values, got 3"}));
  EXPECT_TRUE(throws_input_error(parse("camera: 5\n"), {"'camera'", "expected a mapping, got '5'"}));
  EXPECT_TRUE(throws_input_error(parse("fusion: nerf\n"), {"'fusion'", "one of visual_hull, tsdf", "got 'nerf'"}));
  EXPECT_TRUE(throws_input_error(parse("camera: {fov_deg: 200}\n"), {"cfg.yaml", "'camera'", "fov_deg must be in (0, 180), got 200"}));
  EXPECT_TRUE(throws_input_error(parse("num_frames: 0\n"), {"cfg.yaml", "num_frames must be positive"}));
  EXPECT_TRUE(throws_input_error(parse("name: a\nname: b\n"), {"cfg.yaml:2", "'name'", "duplicate key"}));
  EXPECT_TRUE(throws_input_error(parse("name: [\n"), {"cfg.yaml:", "YAML syntax error"}));
  EXPECT_TRUE(throws_input_error(parse("- 1\n- 2\n"), {"cfg.yaml", "expected a mapping of options"}));
  EXPECT_TRUE(throws_input_error([] { load_config<RunOptions>("/nonexistent/x.yaml"); }, {"/nonexistent/x.yaml", "does not exist"}));
}

TEST(Config, CommandLineOverrides) {
  RunOptions o;
  const std::vector<std::string> sets = {"camera.fov_deg=30", "thresholds=[2, 3]", "name=run 7", "focal=null"};
  o.focal = 1.0;
  apply_config_overrides(o, sets);
  EXPECT_EQ(o.camera.fov_deg, 30);
  EXPECT_EQ(o.thresholds, (std::vector<double>{2, 3}));
  EXPECT_EQ(o.name, "run 7");
  EXPECT_FALSE(o.focal.has_value());
  const std::vector<std::string> bad = {"camera.fvo=1"};
  EXPECT_TRUE(throws_input_error([&] { apply_config_overrides(o, bad); }, {"--set 'camera.fvo=1'", "unknown key", "camera.fvo"}));
  const std::vector<std::string> malformed = {"camera"};
  EXPECT_TRUE(throws_input_error([&] { apply_config_overrides(o, malformed); }, {"not of the form"}));
}

}  // namespace
}  // namespace host3r::core
