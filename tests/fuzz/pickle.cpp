// Fuzz target: raw pickle bytes (the unpickler of .pth files and HO3D meta), and the ndarray
// reconstruction of what they build.
#include "core/io/pickle.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  host3r::fuzz::run_reader([&] {
    const auto root = host3r::core::unpickle(std::span<const uint8_t>(data, size), "fuzz.pkl");
    (void)host3r::core::ndarray_from_pickle(*root, "fuzz.pkl");
  });
  return 0;
}
