#include "core/io/json.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "core/io/io_test_util.h"
#include "core/io/pose_file.h"
#include "core/io/safetensors.h"

namespace host3r::core {
namespace {

using testing::TempDir;
using testing::throws_input_error;

std::string nested(const std::string& open, const std::string& close, size_t depth, const std::string& inner = "1") {
  std::string s;
  s.reserve(depth * (open.size() + close.size()) + inner.size());
  for (size_t i = 0; i < depth; ++i) s += open;
  s += inner;
  for (size_t i = 0; i < depth; ++i) s += close;
  return s;
}

TEST(Json, ParsesAndNamesTheSourceOfErrors) {
  const nlohmann::json j = parse_json(R"({"a": [1, 2.5, "x"], "b": {"c": null}})", "t.json");
  EXPECT_EQ(j["a"][1].get<double>(), 2.5);
  EXPECT_TRUE(throws_input_error([] { parse_json(R"({"a": [1, 2)", "broken.json"); }, {"broken.json", "not valid JSON"}));
  EXPECT_TRUE(throws_input_error([] { parse_json("", "empty.json"); }, {"empty.json", "not valid JSON"}));
}

TEST(Json, NumberOutOfRangeIsAnInputError) {
  EXPECT_TRUE(throws_input_error([] { parse_json(R"({"x": 1e400})", "big.json"); }, {"big.json", "not valid JSON"}));
}

TEST(Json, NestingIsBounded) {
  // kMaxJsonDepth levels parse; one more is refused, arrays and objects alike.
  EXPECT_NO_THROW(parse_json(nested("[", "]", kMaxJsonDepth), "ok.json"));
  EXPECT_TRUE(throws_input_error([] { parse_json(nested("[", "]", kMaxJsonDepth + 1), "deep.json"); },
                                 {"deep.json", "nested deeper than 64 levels"}));
  EXPECT_TRUE(throws_input_error([] { parse_json(nested("{\"k\":", "}", kMaxJsonDepth + 1), "deep.json"); },
                                 {"deep.json", "nested deeper than 64 levels"}));
  // A million levels (2 MB): an error, not a stack overflow while destroying or printing it.
  EXPECT_TRUE(throws_input_error([] { parse_json(nested("[", "]", 1000000), "million.json"); },
                                 {"million.json", "nested deeper than"}));
  EXPECT_TRUE(throws_input_error([] { parse_json(std::string(1000000, '['), "unclosed.json"); },
                                 {"unclosed.json", "nested deeper than"}));
}

TEST(Json, ReadersOfOutsideFilesAreBounded) {
  TempDir dir("json");
  // poses.json with a million-deep matrix and a 1e400 entry.
  EXPECT_TRUE(throws_input_error(
      [] { parse_poses_json(R"({"frames": [{"id": 0, "world_from_cam": )" + nested("[", "]", 1000000) + "}]}", "p.json"); },
      {"p.json", "nested deeper than"}));
  EXPECT_TRUE(throws_input_error(
      [] { parse_poses_json(R"({"frames": [{"id": 1e400, "world_from_cam": []}]})", "p.json"); }, {"p.json", "not valid JSON"}));
  // A safetensors header whose "shape" is a million levels deep.
  const std::string header = R"({"x": {"dtype": "F32", "shape": )" + nested("[", "]", 1000000) + R"(, "data_offsets": [0, 4]}})";
  std::string bytes(8, '\0');
  const uint64_t n = header.size();
  for (int i = 0; i < 8; ++i) bytes[size_t(i)] = char((n >> (8 * i)) & 0xff);
  bytes += header + std::string(4, '\0');
  write_file_atomic(dir / "deep.safetensors", bytes);
  EXPECT_TRUE(throws_input_error([&] { SafetensorsFile::open(dir / "deep.safetensors"); },
                                 {"deep.safetensors", "safetensors header", "nested deeper than"}));
  // A missing file is named.
  EXPECT_TRUE(throws_input_error([&] { read_json_file(dir / "none.json"); }, {"none.json"}));
}

}  // namespace
}  // namespace host3r::core
