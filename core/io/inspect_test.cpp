#include "core/io/inspect.h"

#include <gtest/gtest.h>

#include "core/io/exr.h"
#include "core/io/hdf5.h"
#include "core/io/image.h"
#include "core/io/io_test_util.h"
#include "core/io/npy.h"
#include "core/io/safetensors.h"

namespace host3r::core {
namespace {

using testing::TempDir;
using testing::throws_input_error;

void expect_contains(const std::string& text, const std::vector<std::string>& parts) {
  for (const auto& p : parts) EXPECT_NE(text.find(p), std::string::npos) << "'" << p << "' not in:\n" << text;
}

TEST(Inspect, SummarisesEveryFormat) {
  TempDir dir("inspect");
  const InspectOptions stats{.stats = true};
  SafetensorsWriter st;
  st.add<float>("w", {2, 2}, std::vector<float>{-1, 0, 2, 3});
  st.set_metadata("format", "pt");
  st.write(dir / "m.safetensors");
  expect_contains(inspect_file(dir / "m.safetensors", stats), {"1 tensors", "w  f32 [2,2]", "min -1", "max 3", "mean 1", "format = pt"});

  {
    auto f = h5::File::create(dir / "s.h5");
    f.write<uint8_t>("frames/rgb", std::vector<uint8_t>(12, 9), {1, 2, 2, 3});
    f.write_string("name", "mug");
    f.set_attr("K", std::vector<double>{1.5, 2});
    f.open_group("frames").set_attr("count", 1);
  }
  expect_contains(inspect_file(dir / "s.h5", stats),
                  {"frames/", "@count = 1", "rgb  u8 [1,2,2,3]", "min 9", "name  string []  \"mug\"", "@K = [1.5, 2]"});

  write_npy(dir / "a.npy", NpyArray::from<double>({3}, std::vector<double>{1, 2, 6}));
  expect_contains(inspect_file(dir / "a.npy", stats), {"a.npy  f64 [3]", "mean 3"});
  NpzWriter npz;
  npz.add<int32_t>("ids", {2}, std::vector<int32_t>{4, 5});
  npz.write(dir / "b.npz");
  expect_contains(inspect_file(dir / "b.npz"), {"1 arrays", "ids  i32 [2]"});

  write_depth_exr(dir / "d.exr", 2, 1, {0.5f, 1.5f});
  expect_contains(inspect_file(dir / "d.exr", stats), {"exr: 2x1, 1 channels", "Z  float", "min 0.5", "max 1.5"});

  ImageU8 im(3, 2, 3, 200);
  write_image(dir / "i.png", im);
  expect_contains(inspect_file(dir / "i.png", stats), {"image (png): 3x2, 3 channels [R,G,B], uint8", "R  min 200"});

  write_file_atomic(dir / "t.obj", std::string_view("v 0 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\n"));
  expect_contains(inspect_file(dir / "t.obj"), {"mesh: 3 vertices, 1 triangles", "extent (2, 1, 0)"});

  write_file_atomic(dir / "x.weird", std::string_view("?"));
  EXPECT_TRUE(throws_input_error([&] { inspect_file(dir / "x.weird"); }, {"x.weird", "unknown file type '.weird'", ".safetensors"}));
}

}  // namespace
}  // namespace host3r::core
