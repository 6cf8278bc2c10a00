// Fuzz target: PNG files (header, then pixels through OpenImageIO, within kMaxImagePixels).
#include "core/io/image.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = host3r::fuzz::input_file(data, size, ".png");
  host3r::fuzz::run_reader([&] {
    (void)host3r::core::read_image_info(path);
    (void)host3r::core::read_image_u8(path);
  });
  return 0;
}
