// Fuzz target: HDF5 files as `host3r inspect --stats` walks them (superblock, groups, datasets,
// attributes, shapes, types, data), the metadata layer every shard read goes through.
#include "core/io/inspect.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = host3r::fuzz::input_file(data, size, ".h5");
  host3r::fuzz::run_reader([&] { (void)host3r::core::inspect_file(path, {.stats = true}); });
  return 0;
}
