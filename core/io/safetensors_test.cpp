#include "core/io/safetensors.h"

#include <gtest/gtest.h>

#include "core/io/io_test_util.h"

namespace host3r::core {
namespace {

using testing::TempDir;
using testing::throws_input_error;

// A safetensors file from a raw header text and a data buffer of `data_bytes` zero bytes.
void write_raw(const fs::path& path, const std::string& header, size_t data_bytes, uint64_t length_override = 0) {
  std::vector<uint8_t> out(8);
  const uint64_t n = length_override ? length_override : header.size();
  for (int i = 0; i < 8; ++i) out[size_t(i)] = uint8_t(n >> (8 * i));
  out.insert(out.end(), header.begin(), header.end());
  out.resize(out.size() + data_bytes, 0);
  testing::write_bytes(path, out);
}

TEST(Safetensors, RoundTripAllDtypesAndMetadata) {
  TempDir dir("st");
  const fs::path path = dir / "model.safetensors";
  const std::vector<float> w = {1.5f, -2.0f, 3.25f, 0.0f, 1e-3f, 7.0f};
  const std::vector<int64_t> idx = {-1, 0, 1ll << 50};
  const std::vector<uint8_t> mask = {0, 1, 1, 0};
  SafetensorsWriter writer;
  writer.add<float>("enc.weight", {2, 3}, w);
  writer.add<int64_t>("pos", {3}, idx);
  writer.add<uint8_t>("mask", {2, 2}, mask);
  writer.add_f32_as("half", DType::kF16, {2, 3}, w);
  writer.add_f32_as("brain", DType::kBF16, {6}, w);
  writer.add<float>("empty", {0, 4}, std::span<const float>());
  writer.add<double>("scalar", {}, std::vector<double>{2.5});
  writer.set_metadata("format", "pt");
  writer.write(path);
  EXPECT_EQ((fs::file_size(path) - 8 - SafetensorsFile::open(path).header_size()), 24 + 24 + 4 + 12 + 12 + 0 + 8);

  const auto f = SafetensorsFile::open(path);
  EXPECT_EQ(f.header_size() % 8, 0u);
  EXPECT_EQ(f.names(), (std::vector<std::string>{"enc.weight", "pos", "mask", "half", "brain", "empty", "scalar"}));
  EXPECT_EQ(f.metadata().at("format"), "pt");
  const auto& t = f.tensor("enc.weight");
  EXPECT_EQ(t.dtype, DType::kF32);
  EXPECT_EQ(t.shape, (std::vector<int64_t>{2, 3}));
  const std::vector<int64_t> shape23 = {2, 3};
  EXPECT_EQ(f.read_f32("enc.weight", shape23), w);
  EXPECT_EQ(f.tensor("pos").bytes.size(), 24u);
  int64_t big;
  std::memcpy(&big, f.tensor("pos").bytes.data() + 16, 8);
  EXPECT_EQ(big, 1ll << 50);
  const auto h = f.read_f32("half");
  const auto b = f.read_f32("brain");
  for (size_t i = 0; i < w.size(); ++i) {
    EXPECT_NEAR(h[i], w[i], std::abs(w[i]) * 1e-3f + 1e-6f);
    EXPECT_NEAR(b[i], w[i], std::abs(w[i]) * 8e-3f + 1e-6f);
  }
  EXPECT_EQ(f.tensor("empty").numel(), 0u);
  EXPECT_EQ(f.read_f32("scalar"), std::vector<float>{2.5f});
  EXPECT_TRUE(throws_input_error([&] { f.tensor("nope"); }, {path.string(), "no tensor 'nope'"}));
  const std::vector<int64_t> wrong = {3, 2};
  EXPECT_TRUE(throws_input_error([&] { f.read_f32("enc.weight", wrong); },
                                 {path.string(), "'enc.weight' has shape [2,3], expected [3,2]"}));
}

TEST(Safetensors, CorruptHeadersAreRejectedWithReasons) {
  TempDir dir("st");
  const auto p = [&](const std::string& name) { return dir / (name + ".safetensors"); };
  const auto check = [&](const std::string& name, const std::string& header, size_t data,
                         std::vector<std::string> parts, uint64_t len = 0) {
    write_raw(p(name), header, data, len);
    parts.push_back(p(name).string());
    EXPECT_TRUE(throws_input_error([&] { SafetensorsFile::open(p(name)); }, parts)) << name;
  };
  const std::string ok = R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
  write_raw(p("ok"), ok, 8);
  EXPECT_NO_THROW(SafetensorsFile::open(p("ok")));

  testing::write_bytes(p("tiny"), {1, 2, 3});
  EXPECT_TRUE(throws_input_error([&] { SafetensorsFile::open(p("tiny")); }, {"tiny.safetensors", "truncated"}));
  check("length", ok, 8, {"header length 1000", "exceeds the file size"}, 1000);
  check("json", R"({"a":{"dtype":"F32",)", 0, {"not valid JSON"});
  check("notobj", R"(["a"])", 0, {"does not start with"});
  check("dtype", R"({"a":{"dtype":"F7","shape":[2],"data_offsets":[0,8]}})", 8, {"tensor 'a'", "unknown dtype 'F7'"});
  check("shape", R"({"a":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", 8,
        {"tensor 'a'", "shape [3]", "12 bytes", "span 8 bytes"});
  check("negshape", R"({"a":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", 8, {"tensor 'a'", "non-negative"});
  check("range", R"({"a":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})", 8, {"tensor 'a'", "past the end"});
  check("backwards", R"({"a":{"dtype":"F32","shape":[0],"data_offsets":[8,0]}})", 8, {"tensor 'a'", "begin > end"});
  check("overlap",
        R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
        12, {"tensor 'b'", "overlap"});
  check("hole",
        R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"b":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})",
        12, {"hole", "tensor 'b'"});
  check("trailing", ok, 12, {"trailing"});
  check("duplicate",
        R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", 8,
        {"duplicate key 'a'"});
  check("meta", R"({"__metadata__":{"k":3},"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", 8,
        {"__metadata__", "'k'", "expected a string"});
  check("field", R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8],"x":1}})", 8, {"tensor 'a'", "unknown field 'x'"});
  check("offsets", R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0]}})", 8, {"tensor 'a'", "data_offsets"});
  // A truncated real file: the header claims more data than remains.
  SafetensorsWriter w;
  w.add<float>("x", {100}, std::vector<float>(100, 1.0f));
  w.write(p("full"));
  testing::truncate_file(p("full"), fs::file_size(p("full")) - 40);
  EXPECT_TRUE(throws_input_error([&] { SafetensorsFile::open(p("full")); }, {"full.safetensors", "tensor 'x'", "past the end"}));
}

}  // namespace
}  // namespace host3r::core
