// Fuzz target: torch zip checkpoints (.pth): zip directory, data.pkl, storages, tensor records;
// tensors up to 64 MiB are gathered (larger ones are bounded by the documented 8 GiB cap).
#include "core/io/pickle.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = host3r::fuzz::input_file(data, size, ".pth");
  host3r::fuzz::run_reader([&] {
    const auto checkpoint = host3r::core::TorchCheckpoint::open(path);
    for (const auto& [name, tensor] : checkpoint.state_dict())
      if (tensor.numel() <= (uint64_t(1) << 24)) (void)tensor.contiguous_bytes();
  });
  return 0;
}
