// Fuzz target: .npz archives (zip records, zip64, deflate, CRC) and every array in them.
#include "core/io/npy.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = host3r::fuzz::input_file(data, size, ".npz");
  host3r::fuzz::run_reader([&] {
    const auto npz = host3r::core::NpzFile::open(path);
    for (const auto& name : npz.names()) (void)npz.read(name);
  });
  return 0;
}
