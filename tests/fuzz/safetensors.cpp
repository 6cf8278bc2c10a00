// Fuzz target: safetensors files (header JSON, dtypes, shapes, offsets) and every tensor read.
#include "core/io/safetensors.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = host3r::fuzz::input_file(data, size, ".safetensors");
  host3r::fuzz::run_reader([&] {
    const auto file = host3r::core::SafetensorsFile::open(path);
    for (const auto& name : file.names()) (void)file.read_f32(name);
  });
  return 0;
}
