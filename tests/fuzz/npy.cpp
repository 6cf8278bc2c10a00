// Fuzz target: .npy bytes (magic, header dict, dtype, shape, order, data size).
#include "core/io/npy.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  host3r::fuzz::run_reader([&] { (void)host3r::core::parse_npy(std::span<const uint8_t>(data, size), "fuzz.npy"); });
  return 0;
}
