// Fuzz target: poses JSON files (`host3r eval poses --est`, infer/recon inputs): JSON syntax and
// nesting, the format key, frame ids, 4x4 matrices.
#include "core/io/pose_file.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  host3r::fuzz::run_reader([&] {
    (void)host3r::core::parse_poses_json(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
  });
  return 0;
}
