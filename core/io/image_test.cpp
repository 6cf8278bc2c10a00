#include "core/io/image.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <ImfPreviewImage.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include "core/io/exr.h"
#include "core/io/io_test_util.h"

// OIIO's PNG reader reports libpng errors through setjmp/longjmp, which skips the destructor of
// a std::string inside ImageInput::geterror (a 31-byte leak per truncated PNG, not ours).
extern "C" const char* __lsan_default_suppressions() { return "leak:OpenImageIO_v2_4::ImageInput::geterror\n"; }

namespace host3r::core {
namespace {

using testing::TempDir;
using testing::throws_input_error;

ImageU8 gradient(int w, int h, int c) {
  ImageU8 im(w, h, c);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < c; ++k) im.at(x, y, k) = uint8_t((x * 7 + y * 13 + k * 50) % 256);
  return im;
}

TEST(Image, CropAndPixelExtent) {
  const ImageU8 im = gradient(9, 7, 3);
  const ImageU8 c = crop_image(im, 2, 3, 4, 2);
  ASSERT_EQ(c.width, 4);
  ASSERT_EQ(c.height, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(c.at(x, y, k), im.at(x + 2, y + 3, k));
  // Pixels (1, 5) and (6, 2) about the point (4.5, 3.5): x reaches |1.5 - 4.5| + 0.5 = 3.5 and
  // |6.5 - 4.5| + 0.5 = 2.5; y reaches |5.5 - 3.5| + 0.5 = 2.5 and |2.5 - 3.5| + 0.5 = 1.5.
  const PixelExtent e = pixel_extent_about(9, 7, 4.5, 3.5, [](int x, int y) {
    return (x == 1 && y == 5) || (x == 6 && y == 2);
  });
  EXPECT_TRUE(e.any);
  EXPECT_DOUBLE_EQ(e.x, 3.5);
  EXPECT_DOUBLE_EQ(e.y, 2.5);
  // The whole image about its centre: the half-size.
  const PixelExtent all = pixel_extent_about(9, 7, 4.5, 3.5, [](int, int) { return true; });
  EXPECT_DOUBLE_EQ(all.x, 4.5);
  EXPECT_DOUBLE_EQ(all.y, 3.5);
  const PixelExtent none = pixel_extent_about(9, 7, 4.5, 3.5, [](int, int) { return false; });
  EXPECT_FALSE(none.any);
  EXPECT_EQ(none.x, 0.0);
}

TEST(Image, PngRoundTripIsExact) {
  TempDir dir("image");
  for (int c : {1, 3, 4}) {
    const auto im = gradient(37, 21, c);
    const auto path = dir / ("a" + std::to_string(c) + ".png");
    write_image(path, im);
    const auto back = read_image_u8(path);
    EXPECT_EQ(back.width, 37);
    EXPECT_EQ(back.height, 21);
    EXPECT_EQ(back.channels, c);
    EXPECT_EQ(back.data, im.data);
    EXPECT_EQ(read_image_info(path).format, "png");
  }
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 3);  // no temp files left behind
}

TEST(Image, JpegRoundTripIsClose) {
  TempDir dir("image");
  ImageU8 im(32, 16, 3, 0);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 32; ++x)
      for (int k = 0; k < 3; ++k) im.at(x, y, k) = uint8_t(60 + 4 * x + 2 * k);
  write_image(dir / "a.jpg", im);
  const auto back = read_image_u8(dir / "a.jpg");
  ASSERT_EQ(back.data.size(), im.data.size());
  double err = 0;
  for (size_t i = 0; i < im.data.size(); ++i) err += std::abs(int(im.data[i]) - int(back.data[i]));
  EXPECT_LT(err / double(im.data.size()), 3.0);
}

TEST(Image, ExrFloatRoundTripAndChannelConversion) {
  TempDir dir("image");
  ImageF32 im(5, 4, 3);
  for (size_t i = 0; i < im.data.size(); ++i) im.data[i] = 0.25f * float(i) - 3.0f;
  write_image(dir / "a.exr", im);
  const auto back = read_image_f32(dir / "a.exr");
  EXPECT_EQ(back.data, im.data);
  const auto rgba = read_image_f32(dir / "a.exr", 4);
  EXPECT_EQ(rgba.channels, 4);
  EXPECT_EQ(rgba.at(2, 1, 3), 1.0f);
  EXPECT_EQ(rgba.at(2, 1, 1), im.at(2, 1, 1));
  const auto grey = gradient(3, 2, 1);
  write_image(dir / "g.png", grey);
  const auto rgb = read_image_u8(dir / "g.png", 3);
  EXPECT_EQ(rgb.at(2, 1, 2), grey.at(2, 1, 0));
}

TEST(Image, ErrorsNameTheFile) {
  TempDir dir("image");
  EXPECT_TRUE(throws_input_error([&] { read_image_u8(dir / "missing.png"); }, {"missing.png", "does not exist"}));
  testing::write_bytes(dir / "junk.png", {1, 2, 3, 4, 5, 6, 7, 8, 9});
  EXPECT_TRUE(throws_input_error([&] { read_image_u8(dir / "junk.png"); }, {"junk.png"}));
  write_image(dir / "t.png", gradient(64, 64, 3));
  testing::truncate_file(dir / "t.png", 100);
  EXPECT_TRUE(throws_input_error([&] { read_image_u8(dir / "t.png"); }, {"t.png"}));
  EXPECT_TRUE(throws_input_error([&] { write_image(dir / "x.unknownext", gradient(2, 2, 3)); }, {"x.unknownext"}));
  EXPECT_TRUE(throws_input_error([&] { read_image_u8(dir / "missing.png", 2); }, {"missing.png", "2 channels"}));
}

// CRC-32 (IEEE) of a PNG chunk's type and data.
uint32_t png_crc(const std::vector<uint8_t>& bytes) {
  uint32_t c = 0xffffffffu;
  for (uint8_t b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

// A ~150-byte PNG (one compressed row) whose header claims 30000 x 30000 RGB (2.7 GB of
// pixels): refused from the header, before any pixel memory.
TEST(Image, HugeDeclaredSizeRefusedBeforeAllocation) {
  TempDir dir("image");
  std::vector<uint8_t> png{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13};
  std::vector<uint8_t> ihdr{'I', 'H', 'D', 'R', 0, 0, 0x75, 0x30, 0, 0, 0x75, 0x30, 8, 2, 0, 0, 0};
  auto put32 = [](std::vector<uint8_t>& v, uint32_t x) {
    for (int s = 24; s >= 0; s -= 8) v.push_back(uint8_t(x >> s));
  };
  png.insert(png.end(), ihdr.begin(), ihdr.end());
  put32(png, png_crc(ihdr));
  std::vector<uint8_t> row(1 + 3 * 30000, 0);
  uLongf packed_size = compressBound(uLong(row.size()));
  std::vector<uint8_t> idat{'I', 'D', 'A', 'T'};
  idat.resize(4 + packed_size);
  ASSERT_EQ(compress2(idat.data() + 4, &packed_size, row.data(), uLong(row.size()), 9), Z_OK);
  idat.resize(4 + packed_size);
  put32(png, uint32_t(packed_size));
  png.insert(png.end(), idat.begin(), idat.end());
  put32(png, png_crc(idat));
  put32(png, 0);
  const std::vector<uint8_t> iend{'I', 'E', 'N', 'D'};
  png.insert(png.end(), iend.begin(), iend.end());
  put32(png, png_crc(iend));
  testing::write_bytes(dir / "huge.png", png);
  EXPECT_TRUE(throws_input_error([&] { read_image_u8(dir / "huge.png"); },
                                 {"huge.png", "30000x30000", "more than this reader accepts"}));
  {  // An EXR whose data window is 32768 x 32768 (no pixels written).
    Imf::Header header(32768, 32768);
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    Imf::OutputFile out((dir / "huge.exr").c_str(), header);
  }
  EXPECT_TRUE(throws_input_error([&] { read_exr(dir / "huge.exr", {"Z"}); },
                                 {"huge.exr", "32768x32768", "larger than this reader accepts"}));
}

TEST(Exr, NamedChannelsRoundTrip) {
  TempDir dir("exr");
  ExrImage im(6, 3);
  std::vector<float> x(18), y(18), z(18), conf(18);
  for (int i = 0; i < 18; ++i) {
    x[i] = float(i);
    y[i] = -float(i) * 0.5f;
    z[i] = 1.0f + 0.001f * float(i);
    conf[i] = float(i % 4);
  }
  im.add("X", x);
  im.add("Y", y);
  im.add("Z", z);
  im.add("conf", conf);
  write_exr(dir / "pm.exr", im);
  const auto info = read_exr_info(dir / "pm.exr");
  EXPECT_EQ(info.width, 6);
  EXPECT_EQ(info.height, 3);
  ASSERT_EQ(info.channels.size(), 4u);
  EXPECT_EQ(info.channels[0].type, "float");
  const auto back = read_exr(dir / "pm.exr", {"conf", "X", "Y", "Z"});
  EXPECT_EQ(back.names[0], "conf");
  EXPECT_EQ(back.channel("X"), x);
  EXPECT_EQ(back.channel("Y"), y);
  EXPECT_EQ(back.channel("Z"), z);
  EXPECT_EQ(back.channel("conf"), conf);
  write_depth_exr(dir / "d.exr", 6, 3, z);
  int w = 0, h = 0;
  EXPECT_EQ(read_depth_exr(dir / "d.exr", &w, &h), z);
  EXPECT_EQ(w, 6);
  EXPECT_EQ(h, 3);
}

// OpenEXR allocates a header attribute at its stated size before reading it: a small file that
// states 1.9 GB for one attribute is refused from the sizes (found by tests/fuzz, exr target).
TEST(Exr, AttributeSizeBeyondTheFileRefusedBeforeOpenExr) {
  TempDir dir("exr");
  write_depth_exr(dir / "d.exr", 4, 4, std::vector<float>(16, 2.0f));
  std::vector<uint8_t> bytes = core::read_file_bytes(dir / "d.exr");
  const std::string key("compression\0compression\0", 24);
  const auto at = std::search(bytes.begin(), bytes.end(), key.begin(), key.end());
  ASSERT_NE(at, bytes.end());
  const size_t size_field = size_t(at - bytes.begin()) + key.size();
  ASSERT_EQ(bytes[size_field], 1u);  // compression is one byte
  bytes[size_field] = 0;
  bytes[size_field + 3] = 0x70;  // 0x70000000 bytes
  testing::write_bytes(dir / "big_attribute.exr", bytes);
  EXPECT_TRUE(throws_input_error([&] { read_exr(dir / "big_attribute.exr", {"Z"}); },
                                 {"big_attribute.exr", "attribute 'compression'", "states 1879048192 bytes"}));
  EXPECT_TRUE(throws_input_error([&] { read_exr_info(dir / "big_attribute.exr"); },
                                 {"big_attribute.exr", "states 1879048192 bytes"}));
  bytes[size_field + 3] = 0x80;  // a negative size
  testing::write_bytes(dir / "negative.exr", bytes);
  EXPECT_TRUE(throws_input_error([&] { read_exr_info(dir / "negative.exr"); }, {"negative.exr", "states -2147483648 bytes"}));
  bytes.resize(size_field - 5);  // ends inside the type name
  testing::write_bytes(dir / "cut.exr", bytes);
  EXPECT_TRUE(throws_input_error([&] { read_exr_info(dir / "cut.exr"); }, {"cut.exr", "ends inside an attribute type"}));
  // The unmodified file still reads.
  EXPECT_EQ(read_exr(dir / "d.exr", {"Z"}).width, 4);
  {  // A 2 x 2 preview image whose width is then stated as 30000 (OpenEXR would allocate 60000 pixels).
    Imf::Header header(4, 4);
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    header.setPreviewImage(Imf::PreviewImage(2, 2));
    std::vector<float> z(16, 1.0f);
    Imf::FrameBuffer fb;
    fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float), 4 * sizeof(float)));
    Imf::OutputFile out((dir / "preview.exr").c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(4);
  }
  EXPECT_EQ(read_exr(dir / "preview.exr", {"Z"}).width, 4);
  bytes = core::read_file_bytes(dir / "preview.exr");
  const std::string preview("preview\0preview\0", 16);
  const auto p = std::search(bytes.begin(), bytes.end(), preview.begin(), preview.end());
  ASSERT_NE(p, bytes.end());
  const size_t width_field = size_t(p - bytes.begin()) + preview.size() + 4;
  ASSERT_EQ(bytes[width_field], 2u);
  bytes[width_field] = 0x30;
  bytes[width_field + 1] = 0x75;  // 30000
  testing::write_bytes(dir / "preview_big.exr", bytes);
  EXPECT_TRUE(throws_input_error([&] { read_exr_info(dir / "preview_big.exr"); },
                                 {"preview_big.exr", "preview attribute 'preview' states 60000 pixels in 24 bytes"}));
}

TEST(Exr, HeaderValidation) {
  TempDir dir("exr");
  write_depth_exr(dir / "d.exr", 4, 4, std::vector<float>(16, 2.0f));
  EXPECT_TRUE(throws_input_error([&] { read_exr(dir / "d.exr", {"conf"}); }, {"d.exr", "channel 'conf'", "missing"}));
  {  // A half-float channel is rejected by the float reader.
    Imf::Header header(4, 4);
    header.channels().insert("Z", Imf::Channel(Imf::HALF));
    std::vector<Imath::half> pixels(16, Imath::half(1.5f));
    Imf::FrameBuffer fb;
    fb.insert("Z", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(pixels.data()), sizeof(Imath::half), 4 * sizeof(Imath::half)));
    Imf::OutputFile out((dir / "h.exr").c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(4);
  }
  EXPECT_EQ(read_exr_info(dir / "h.exr").channels[0].type, "half");
  EXPECT_TRUE(throws_input_error([&] { read_exr(dir / "h.exr", {"Z"}); }, {"h.exr", "channel 'Z'", "half", "expected float"}));
  EXPECT_TRUE(throws_input_error([&] { read_exr(dir / "nope.exr"); }, {"nope.exr", "does not exist"}));
  testing::write_bytes(dir / "bad.exr", {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0, 'x'});
  EXPECT_TRUE(throws_input_error([&] { read_exr(dir / "bad.exr"); }, {"bad.exr"}));
  testing::write_bytes(dir / "magic.exr", {'n', 'o', 't', 'e', 'x', 'r', 0, 0, 0, 0});
  EXPECT_TRUE(throws_input_error([&] { read_exr(dir / "magic.exr"); }, {"magic.exr"}));
  const auto bytes = read_file_bytes(dir / "d.exr");
  testing::write_bytes(dir / "trunc.exr", std::vector<uint8_t>(bytes.begin(), bytes.begin() + ptrdiff_t(bytes.size() - 20)));
  EXPECT_TRUE(throws_input_error([&] { read_exr(dir / "trunc.exr", {"Z"}); }, {"trunc.exr"}));
}

}  // namespace
}  // namespace host3r::core
