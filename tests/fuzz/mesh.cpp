// Fuzz target: the mesh loader front end (declared-size checks, then assimp and validation).
// The first byte picks the extension (.obj .ply .stl .glb .off), the rest is the file.
#include "core/io/mesh_io.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".obj", ".ply", ".stl", ".glb", ".off"};
  const auto path = host3r::fuzz::input_file(data + 1, size - 1, kExtensions[data[0] % 5]);
  host3r::fuzz::run_reader([&] { (void)host3r::core::load_mesh(path); });
  return 0;
}
