#include "core/io/hdf5.h"

#include <gtest/gtest.h>

#include <hdf5.h>
#include <sys/resource.h>

#include <cstring>
#include <numeric>

#include "core/io/io_test_util.h"

namespace host3r::core::h5 {
namespace {

using core::testing::TempDir;
using core::testing::throws_input_error;

template <typename T>
std::vector<T> iota_vec(size_t n, T start = T(0)) {
  std::vector<T> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = T(start + T(i));
  return v;
}

TEST(Hdf5, RoundTripDatasetsAttributesStrings) {
  TempDir dir("h5");
  const fs::path path = dir / "shard.h5";
  {
    File f = File::create(path);
    EXPECT_FALSE(fs::exists(path));  // published only on close
    Group frames = f.create_group("frames");
    frames.write<uint8_t>("rgb", iota_vec<uint8_t>(2 * 4 * 5 * 3), {2, 4, 5, 3});
    frames.write<float>("depth", iota_vec<float>(2 * 4 * 5, 0.5f), {2, 4, 5});
    f.write<double>("cam/K", iota_vec<double>(9), {3, 3});  // intermediate group created
    f.write<int32_t>("ids", iota_vec<int32_t>(7, -3), {7});
    f.write<int64_t>("big", std::vector<int64_t>{int64_t(1) << 40}, {});  // scalar
    f.write_string("name", "hand-object");
    f.write_strings("objects", {"mug", "", "drill \xc3\xa9"});
    f.set_attr("version", 3);
    f.set_attr("scale", 0.25);
    f.set_attr("method", std::string("hoST3R"));
    f.set_attr("K", std::vector<double>{1, 2, 3});
    f.set_attr("dims", std::vector<int>{512, 384});
    frames.set_attr("count", 2);
    f.set_attr("version", 4);  // overwrite
    f.close();
  }
  ASSERT_TRUE(fs::exists(path));
  File f = File::open(path);
  EXPECT_EQ(f.children(), (std::vector<std::string>{"big", "cam", "frames", "ids", "name", "objects"}));
  EXPECT_EQ(f.child_kind("frames"), ChildKind::kGroup);
  EXPECT_EQ(f.child_kind("ids"), ChildKind::kDataset);
  EXPECT_TRUE(f.exists("cam/K"));
  EXPECT_FALSE(f.exists("cam/nope/x"));
  Dataset rgb = f.open_dataset("frames/rgb");
  EXPECT_EQ(rgb.shape(), (std::vector<int64_t>{2, 4, 5, 3}));
  EXPECT_EQ(rgb.dtype(), DType::kU8);
  EXPECT_EQ(rgb.read<uint8_t>(), iota_vec<uint8_t>(120));
  EXPECT_EQ(rgb.read_slab<uint8_t>(1), iota_vec<uint8_t>(60, 60));
  const std::vector<int64_t> depth_shape = {2, 4, 5};
  EXPECT_EQ(f.read<float>("frames/depth", depth_shape), iota_vec<float>(40, 0.5f));
  EXPECT_EQ(f.read<double>("cam/K"), iota_vec<double>(9));
  EXPECT_EQ(f.read<int32_t>("ids"), iota_vec<int32_t>(7, -3));
  EXPECT_EQ(f.read<int64_t>("big"), std::vector<int64_t>{int64_t(1) << 40});
  EXPECT_EQ(f.read_string("name"), "hand-object");
  EXPECT_EQ(f.read_strings("objects"), (std::vector<std::string>{"mug", "", "drill \xc3\xa9"}));
  EXPECT_EQ(f.attr_i64("version"), 4);
  EXPECT_EQ(f.attr_f64("scale"), 0.25);
  EXPECT_EQ(f.attr_string("method"), "hoST3R");
  EXPECT_EQ(f.attr_f64_array("K"), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(f.attr_i64_array("dims"), (std::vector<int64_t>{512, 384}));
  EXPECT_EQ(f.open_group("frames").attr_i64("count"), 2);
  EXPECT_EQ(f.attr_names(), (std::vector<std::string>{"K", "dims", "method", "scale", "version"}));
  EXPECT_EQ(f.attr_info("K").shape, (std::vector<int64_t>{3}));
  EXPECT_TRUE(f.attr_info("method").is_string);
}

TEST(Hdf5, ExtendableAppendAndCompression) {
  TempDir dir("h5");
  const fs::path path = dir / "grow.h5";
  {
    File f = File::create(path);
    Dataset d = f.create_dataset("frames", DType::kF32, {0, 64, 64}, {.deflate_level = 6, .extendable = true});
    for (int i = 0; i < 3; ++i) {
      std::vector<float> frame(64 * 64, float(i));
      EXPECT_EQ(d.append<float>(frame), i);
    }
  }
  File f = File::open(path);
  Dataset d = f.open_dataset("frames");
  EXPECT_EQ(d.shape(), (std::vector<int64_t>{3, 64, 64}));
  EXPECT_EQ(d.read_slab<float>(2), std::vector<float>(4096, 2.0f));
  EXPECT_LT(fs::file_size(path), 3 * 4096 * 4 / 4);  // constant frames compress well
}

TEST(Hdf5, ErrorsNameFileAndObject) {
  TempDir dir("h5");
  const fs::path path = dir / "e.h5";
  {
    File f = File::create(path);
    f.write<double>("grp/x", iota_vec<double>(6), {2, 3});
    f.write_string("s", "text");
  }
  File f = File::open(path);
  const std::string file = path.string();
  EXPECT_TRUE(throws_input_error([&] { f.read<float>("grp/x"); }, {file + ":/grp/x", "has type f64, expected f32"}));
  const std::vector<int64_t> wrong = {3, 3};
  EXPECT_TRUE(throws_input_error([&] { f.read<double>("grp/x", wrong); }, {file + ":/grp/x", "[2,3]", "expected [3,3]"}));
  EXPECT_TRUE(throws_input_error([&] { f.open_dataset("grp/y"); }, {file + ":/grp/y", "does not exist"}));
  EXPECT_TRUE(throws_input_error([&] { f.open_group("nope"); }, {file + ":/nope", "does not exist"}));
  EXPECT_TRUE(throws_input_error([&] { f.open_group("grp").open_dataset("x").read_slab<double>(5); }, {":/grp/x", "index 5"}));
  EXPECT_TRUE(throws_input_error([&] { f.attr_i64("missing"); }, {file, "no attribute 'missing'"}));
  EXPECT_TRUE(throws_input_error([&] { f.open_dataset("s").dtype(); }, {":/s", "unsupported element type string"}));
  EXPECT_TRUE(throws_input_error([&] { f.read_strings("grp/x"); }, {":/grp/x", "expected string"}));
  // Writing into a read-only file fails cleanly too.
  EXPECT_TRUE(throws_input_error([&] { f.create_group("new"); }, {file + ":/new", "cannot create group"}));
}

TEST(Hdf5, CorruptFilesGiveInputError) {
  TempDir dir("h5");
  const fs::path good = dir / "good.h5";
  {
    File f = File::create(good);
    f.write<float>("data", iota_vec<float>(1 << 16), {1 << 16}, {.deflate_level = 0});
  }
  const auto bytes = read_file_bytes(good);
  for (const size_t keep : {size_t(0), size_t(7), size_t(100), size_t(2000), bytes.size() / 2, bytes.size() - 1}) {
    const fs::path t = dir / ("trunc" + std::to_string(keep) + ".h5");
    core::testing::write_bytes(t, std::vector<uint8_t>(bytes.begin(), bytes.begin() + ptrdiff_t(keep)));
    EXPECT_TRUE(throws_input_error(
        [&] {
          File f = File::open(t);
          f.read<float>("data");
        },
        {t.string()}))
        << keep;
  }
  auto garbage = bytes;
  garbage[0] = 'X';
  core::testing::write_bytes(dir / "magic.h5", garbage);
  EXPECT_TRUE(throws_input_error([&] { File::open(dir / "magic.h5"); }, {"magic.h5", "not an HDF5 file"}));
  EXPECT_TRUE(throws_input_error([&] { File::open(dir / "none.h5"); }, {"none.h5", "does not exist"}));
}

TEST(Hdf5, ExceptionDuringWriteLeavesNoFile) {
  TempDir dir("h5");
  const fs::path path = dir / "partial.h5";
  try {
    File f = File::create(path);
    f.write<float>("a", std::vector<float>{1, 2}, {2});
    throw std::runtime_error("writer failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

// Shapes a file declares but never stores: the product overflowing 64 bits, and 2 GB of
// unallocated chunks. Both are refused by name before anything is allocated for them.
TEST(Hdf5, DeclaredButUnstoredDataRefusedBeforeAllocation) {
  TempDir dir("h5");
  const fs::path path = dir / "huge.h5";
  {
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const auto make = [&](const char* name, std::vector<hsize_t> dims, std::vector<hsize_t> chunk, hid_t type) {
      const hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
      const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
      H5Pset_chunk(plist, int(chunk.size()), chunk.data());
      const hid_t set = H5Dcreate2(file, name, type, space, H5P_DEFAULT, plist, H5P_DEFAULT);
      ASSERT_GE(set, 0) << name;
      H5Dclose(set);
      H5Pclose(plist);
      H5Sclose(space);
    };
    make("overflow", {hsize_t(1) << 32, hsize_t(1) << 32, 16}, {1, 1, 16}, H5T_NATIVE_FLOAT);
    make("unallocated", {hsize_t(1) << 28}, {1 << 20}, H5T_NATIVE_DOUBLE);  // 2 GiB, no chunk written
    H5Fclose(file);
  }
  EXPECT_LT(fs::file_size(path), 100000u);
  File f = File::open(path);
  EXPECT_TRUE(throws_input_error([&] { f.open_dataset("overflow").numel(); },
                                 {"huge.h5:/overflow", "[4294967296,4294967296,16]", "64 bits"}));
  EXPECT_TRUE(throws_input_error([&] { f.read<float>("overflow"); }, {"huge.h5:/overflow"}));
  EXPECT_TRUE(throws_input_error([&] { f.open_dataset("overflow").read_slab<float>(0); }, {"huge.h5:/overflow"}));
  EXPECT_EQ(f.open_dataset("unallocated").numel(), uint64_t(1) << 28);
  EXPECT_TRUE(throws_input_error([&] { f.read<double>("unallocated"); },
                                 {"huge.h5:/unallocated", "268435456 elements", "stores 0 bytes"}));
}

// A variable-length string's length is a 32-bit field in the attribute's own bytes, and libhdf5
// allocates what it says before reading the heap: a 4 GB length in a small file took 4.3 GB and
// 13 s (tests/fuzz: shard target). The metadata probe's child runs under a memory cap and the
// open refuses the file by name, with no such allocation in the caller.
TEST(Hdf5, StringLengthBeyondTheFileRefusedWithoutTheAllocation) {
  TempDir dir("h5");
  const fs::path path = dir / "vlen.h5";
  const std::string value(1234, 's');  // a length to find: 1234 = 0x04d2
  {
    File f = File::create(path);
    f.set_attr_string("format", value);
  }
  EXPECT_EQ(File::open(path).attr_string("format"), value);
  auto bytes = read_file_bytes(path);
  // The disk form of one vlen element: length (u32), then the global heap collection's address
  // (the offset of its "GCOL" signature) and the object's index.
  size_t gcol = 0;
  for (size_t i = 0; i + 4 <= bytes.size(); ++i)
    if (std::memcmp(bytes.data() + i, "GCOL", 4) == 0) gcol = i;
  ASSERT_GT(gcol, 0u);
  int patched = 0;
  for (size_t i = 0; i + 12 <= bytes.size(); ++i) {
    uint32_t length = 0;
    uint64_t address = 0;
    std::memcpy(&length, bytes.data() + i, 4);
    std::memcpy(&address, bytes.data() + i + 4, 8);
    if (length == value.size() && address == gcol) {
      const uint32_t huge = 0xfffffff0u;
      std::memcpy(bytes.data() + i, &huge, 4);
      ++patched;
    }
  }
  ASSERT_EQ(patched, 1);
  const fs::path bad = dir / "vlen_4gb.h5";
  core::testing::write_bytes(bad, bytes);
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
#if defined(__SANITIZE_ADDRESS__)
  // ASan's allocator reports the child's failed allocation and ends it (abort_on_error) instead of
  // returning null: the open refuses the file as a crash of the probe.
  EXPECT_TRUE(throws_input_error([&] { File::open(bad).attr_string("format"); },
                                 {"vlen_4gb.h5", "corrupt HDF5 metadata"}));
#else
  EXPECT_TRUE(throws_input_error([&] { File::open(bad).attr_string("format"); },
                                 {"vlen_4gb.h5", "corrupt HDF5 metadata", "needs more than 256 MB"}));
#endif
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 100 * 1024);  // KB: nothing near 4 GB in this process
}

}  // namespace
}  // namespace host3r::core::h5
