// Fuzz target: OpenEXR files (header, channels, data window, then the pixels).
#include "core/io/exr.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = host3r::fuzz::input_file(data, size, ".exr");
  host3r::fuzz::run_reader([&] {
    (void)host3r::core::read_exr_info(path);
    (void)host3r::core::read_exr(path);
  });
  return 0;
}
