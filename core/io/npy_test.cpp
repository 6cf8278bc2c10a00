#include "core/io/npy.h"

#include <gtest/gtest.h>

#include "core/io/io_test_util.h"
#include "core/io/zip.h"

namespace host3r::core {
namespace {

using testing::TempDir;
using testing::throws_input_error;

std::vector<uint8_t> make_npy(int major, const std::string& header, const std::vector<uint8_t>& data) {
  std::vector<uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', uint8_t(major), 0};
  const size_t n = header.size();
  out.push_back(uint8_t(n));
  out.push_back(uint8_t(n >> 8));
  if (major >= 2) {
    out.push_back(uint8_t(n >> 16));
    out.push_back(uint8_t(n >> 24));
  }
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

template <typename T>
std::vector<uint8_t> raw(const std::vector<T>& v) {
  const auto* p = reinterpret_cast<const uint8_t*>(v.data());
  return std::vector<uint8_t>(p, p + v.size() * sizeof(T));
}

TEST(Npy, RoundTripDtypesAndShapes) {
  TempDir dir("npy");
  const std::vector<float> f = {1, 2, 3, 4, 5, 6};
  write_npy(dir / "f.npy", NpyArray::from<float>({2, 3}, f));
  const auto a = read_npy(dir / "f.npy");
  EXPECT_EQ(a.dtype, DType::kF32);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(a.as<float>(), f);
  EXPECT_EQ(fs::file_size(dir / "f.npy") % 64, 24u % 64);  // 64-byte aligned header + 24 data bytes
  write_npy(dir / "s.npy", NpyArray::from<double>({}, std::vector<double>{3.5}));
  EXPECT_EQ(read_npy(dir / "s.npy").as<double>(), std::vector<double>{3.5});
  write_npy(dir / "e.npy", NpyArray::from<int64_t>({0}, std::vector<int64_t>{}));
  EXPECT_EQ(read_npy(dir / "e.npy").shape, std::vector<int64_t>{0});
  const std::vector<uint8_t> b = {1, 0, 1};
  NpyArray boolean = NpyArray::from<uint8_t>({3}, b);
  boolean.dtype = DType::kBool;
  write_npy(dir / "b.npy", boolean);
  EXPECT_EQ(read_npy(dir / "b.npy").dtype, DType::kBool);
  const std::vector<int32_t> i = {-1, 7};
  write_npy(dir / "i.npy", NpyArray::from<int32_t>({2}, i));
  EXPECT_EQ(read_npy(dir / "i.npy").to_f64(), (std::vector<double>{-1, 7}));
  EXPECT_TRUE(throws_input_error([&] { read_npy(dir / "i.npy").as<float>(); }, {"i.npy", "dtype i32, expected f32"}));
  const std::vector<int64_t> want = {3};
  EXPECT_TRUE(throws_input_error([&] { read_npy(dir / "i.npy").check_shape(want); }, {"i.npy", "[2]", "expected [3]"}));
}

TEST(Npy, HeaderVersionsOrderAndEndianness) {
  const std::vector<float> f = {1, 2, 3, 4, 5, 6};
  for (int major : {1, 2, 3}) {
    const auto a = parse_npy(make_npy(major, "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }\n", raw(f)), "v");
    EXPECT_EQ(a.as<float>(), f) << major;
  }
  // Fortran order: column-major data of [[1,2,3],[4,5,6]] is 1 4 2 5 3 6.
  const std::vector<float> fortran = {1, 4, 2, 5, 3, 6};
  const auto t = parse_npy(make_npy(1, "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }", raw(fortran)), "f");
  EXPECT_EQ(t.as<float>(), f);
  // Big-endian int32 256 and 1.
  const auto be = parse_npy(make_npy(1, "{'descr': '>i4', 'fortran_order': False, 'shape': (2,), }", {0, 0, 1, 0, 0, 0, 0, 1}), "be");
  EXPECT_EQ(be.as<int32_t>(), (std::vector<int32_t>{256, 1}));
  const auto l = parse_npy(make_npy(1, "{\"descr\": \"|u1\", \"shape\": (3L,), \"fortran_order\": False}", {7, 8, 9}), "py2");
  EXPECT_EQ(l.as<uint8_t>(), (std::vector<uint8_t>{7, 8, 9}));
}

TEST(Npy, CorruptFilesNameTheProblem) {
  TempDir dir("npy");
  const std::string h = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
  const auto put = [&](const std::string& name, const std::vector<uint8_t>& bytes) {
    testing::write_bytes(dir / name, bytes);
    return dir / name;
  };
  auto bad_magic = make_npy(1, h, std::vector<uint8_t>(24));
  bad_magic[1] = 'X';
  EXPECT_TRUE(throws_input_error([&] { read_npy(put("m.npy", bad_magic)); }, {"m.npy", "bad magic"}));
  EXPECT_TRUE(throws_input_error([&] { read_npy(put("v.npy", make_npy(9, h, {}))); }, {"v.npy", "version 9.0"}));
  EXPECT_TRUE(throws_input_error([&] { read_npy(put("t.npy", make_npy(1, h, std::vector<uint8_t>(20)))); },
                                 {"t.npy", "truncated", "needs 24 bytes", "has 20"}));
  EXPECT_TRUE(throws_input_error([&] { read_npy(put("x.npy", make_npy(1, h, std::vector<uint8_t>(28)))); },
                                 {"x.npy", "4 trailing bytes"}));
  EXPECT_TRUE(throws_input_error(
      [&] { read_npy(put("c.npy", make_npy(1, "{'descr': '<c8', 'fortran_order': False, 'shape': (1,), }", std::vector<uint8_t>(8)))); },
      {"c.npy", "unsupported .npy dtype '<c8'"}));
  EXPECT_TRUE(throws_input_error(
      [&] { read_npy(put("s.npy", make_npy(1, "{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (1,), }", {}))); },
      {"s.npy", "bad .npy header"}));
  EXPECT_TRUE(throws_input_error(
      [&] { read_npy(put("k.npy", make_npy(1, "{'descr': '<f4', 'shape': (1,), }", std::vector<uint8_t>(4)))); },
      {"k.npy", "lacks 'fortran_order'"}));
  auto short_header = make_npy(1, h, {});
  short_header.resize(30);
  EXPECT_TRUE(throws_input_error([&] { read_npy(put("h.npy", short_header)); }, {"h.npy", "truncated .npy file"}));
  EXPECT_TRUE(throws_input_error(
      [&] { read_npy(put("b.npy", make_npy(1, "{'descr': '|b1', 'fortran_order': False, 'shape': (1,), }", {5}))); },
      {"b.npy", "bool"}));
}

TEST(Npz, RoundTripStoredAndDeflated) {
  TempDir dir("npz");
  std::vector<float> big(10000);
  for (size_t i = 0; i < big.size(); ++i) big[i] = float(i % 17);
  for (bool compress : {false, true}) {
    NpzWriter w;
    w.add<float>("pts", {100, 100}, big);
    w.add<int64_t>("ids", {3}, std::vector<int64_t>{4, 5, 6});
    const fs::path path = dir / (compress ? "c.npz" : "s.npz");
    w.write(path, compress);
    const auto f = NpzFile::open(path);
    EXPECT_EQ(f.names(), (std::vector<std::string>{"pts", "ids"}));
    EXPECT_EQ(f.read("pts").as<float>(), big);
    EXPECT_EQ(f.read("ids").as<int64_t>(), (std::vector<int64_t>{4, 5, 6}));
    EXPECT_EQ(f.read("pts").source, path.string() + ":pts");
    EXPECT_TRUE(throws_input_error([&] { f.read("nope"); }, {path.string(), "no array 'nope'", "pts, ids"}));
    if (compress) {
      EXPECT_LT(fs::file_size(path), 40000u / 4);
    }
  }
}

TEST(Zip, Zip64RecordsRoundTrip) {
  TempDir dir("zip");
  ZipWriter w;
  const std::vector<uint8_t> a = {1, 2, 3, 4, 5};
  w.add("a.bin", a, false);
  w.add("b.bin", std::vector<uint8_t>(1000, 7), true);
  w.write(dir / "z64.zip", /*force_zip64=*/true);
  const auto z = ZipReader::open(dir / "z64.zip");
  ASSERT_EQ(z.entries().size(), 2u);
  EXPECT_EQ(z.read("a.bin"), a);
  EXPECT_EQ(z.read("b.bin"), std::vector<uint8_t>(1000, 7));
  EXPECT_EQ(z.entries()[1].method, 8);
  EXPECT_EQ(std::vector<uint8_t>(z.stored_view(z.entries()[0]).begin(), z.stored_view(z.entries()[0]).end()), a);
}

TEST(Zip, CorruptArchivesAreRejected) {
  TempDir dir("zip");
  ZipWriter w;
  std::vector<uint8_t> payload(4000);
  for (size_t i = 0; i < payload.size(); ++i) payload[i] = uint8_t(i * 31 % 7);
  w.add("a.npy", payload, false);
  w.add("b.npy", payload, true);
  w.write(dir / "ok.zip");
  const auto bytes = read_file_bytes(dir / "ok.zip");
  const auto put = [&](const std::string& name, const std::vector<uint8_t>& b) {
    testing::write_bytes(dir / name, b);
    return dir / name;
  };
  // Truncations lose the end record or cut into the data.
  EXPECT_TRUE(throws_input_error([&] { ZipReader::open(put("t1.zip", {bytes.begin(), bytes.begin() + 3000})); },
                                 {"t1.zip", "no end-of-central-directory"}));
  EXPECT_TRUE(throws_input_error([&] { ZipReader::open(put("t0.zip", {})); }, {"t0.zip", "not a zip archive"}));
  // A bad CRC on a stored entry: flip one data byte (local header 30 + 5 name bytes).
  auto crc = bytes;
  crc[30 + 5 + 100] ^= 0xff;
  const auto zc = ZipReader::open(put("crc.zip", crc));
  EXPECT_TRUE(throws_input_error([&] { zc.read("a.npy"); }, {"crc.zip", "'a.npy'", "CRC-32"}));
  // Corrupt deflate data in the second entry.
  auto def = bytes;
  const size_t second = 30 + 5 + payload.size() + 30 + 5;
  for (size_t i = 0; i < 8; ++i) def[second + i] = 0xff;
  const auto zd = ZipReader::open(put("deflate.zip", def));
  EXPECT_TRUE(throws_input_error([&] { zd.read("b.npy"); }, {"deflate.zip", "'b.npy'"}));
  // Bad local header signature.
  auto local = bytes;
  local[0] = 'Q';
  EXPECT_TRUE(throws_input_error([&] { ZipReader::open(put("local.zip", local)); }, {"local.zip", "'a.npy'", "local header"}));
  // Central directory offset beyond the file.
  auto cd = bytes;
  cd[cd.size() - 6] = 0xff;
  cd[cd.size() - 5] = 0xff;
  EXPECT_TRUE(throws_input_error([&] { ZipReader::open(put("cd.zip", cd)); }, {"cd.zip", "central directory"}));
  // Duplicate entry names.
  auto dup = bytes;
  for (size_t i = 0; i + 5 <= dup.size(); ++i) {
    if (std::equal(dup.begin() + ptrdiff_t(i), dup.begin() + ptrdiff_t(i) + 5, std::string("b.npy").begin())) dup[i] = 'a';
  }
  EXPECT_TRUE(throws_input_error([&] { ZipReader::open(put("dup.zip", dup)); }, {"dup.zip", "'a.npy' twice"}));
  // An .npz whose entry is not a .npy.
  ZipWriter other;
  other.add("readme.txt", payload);
  other.write(dir / "o.npz");
  EXPECT_TRUE(throws_input_error([&] { NpzFile::open(dir / "o.npz"); }, {"o.npz", "'readme.txt'"}));
}

// An entry whose stated size lies: more than deflate can expand its bytes to is refused before
// any buffer is taken; a smaller lie inflates into a buffer sized by the data, then fails.
TEST(Zip, StatedSizesAreCheckedAgainstTheData) {
  TempDir dir("zip");
  ZipWriter w;
  std::vector<uint8_t> payload(100000);
  for (size_t i = 0; i < payload.size(); ++i) payload[i] = uint8_t((uint32_t(i) * 2654435761u) >> 30);
  w.add("z.npy", payload, true);
  w.write(dir / "ok.zip");
  const auto bytes = read_file_bytes(dir / "ok.zip");
  const auto with_stated_size = [&](const std::string& name, uint32_t stated) {
    auto b = bytes;
    const auto put32 = [&](size_t at) {
      for (int k = 0; k < 4; ++k) b[at + size_t(k)] = uint8_t(stated >> (8 * k));
    };
    for (size_t i = 0; i + 4 <= b.size(); ++i) {
      if (b[i] == 'P' && b[i + 1] == 'K' && b[i + 2] == 3 && b[i + 3] == 4) put32(i + 22);  // local header
      if (b[i] == 'P' && b[i + 1] == 'K' && b[i + 2] == 1 && b[i + 3] == 2) put32(i + 24);  // central directory
    }
    testing::write_bytes(dir / name, b);
    return ZipReader::open(dir / name);
  };
  const auto z = ZipReader::open(dir / "ok.zip");
  ASSERT_EQ(z.entries().size(), 1u);
  const uint64_t deflated = z.entries()[0].compressed_size;
  ASSERT_LT(deflated, payload.size() / 2);
  EXPECT_EQ(z.read("z.npy"), payload);
  const auto huge = with_stated_size("huge.zip", 0xfffffff0u);
  EXPECT_TRUE(throws_input_error([&] { huge.read("z.npy"); },
                                 {"huge.zip", "'z.npy'", "states 4294967280 bytes", "deflated bytes can hold"}));
  const auto more = with_stated_size("more.zip", 105000);
  EXPECT_TRUE(throws_input_error([&] { more.read("z.npy"); }, {"more.zip", "'z.npy'", "inflates to 100000 bytes"}));
  const auto less = with_stated_size("less.zip", 50000);
  EXPECT_TRUE(throws_input_error([&] { less.read("z.npy"); }, {"less.zip", "'z.npy'", "more than the stated 50000"}));
}

}  // namespace
}  // namespace host3r::core
