#pragma once
// A small private .npz / .npy reader for the MANO loader, until core/io's npz reader lands
// (then this file goes and the loader calls core/io). Reads numeric arrays (little-endian
// f4, f8, i1..i8, u1..u8, b1), C or Fortran order, from zip archives with stored or deflated
// entries (np.savez / np.savez_compressed, zip64 extra fields included). Values are
// returned as doubles in C (row-major) order.
#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace host3r::datagen::npz_lite {

struct Array {
  std::vector<int64_t> shape;
  std::vector<double> values;  // row-major
  int64_t size() const;
};

// Parses one .npy payload; `what` names it in errors ("file.npz: 'v_template'").
Array parse_npy(std::span<const uint8_t> bytes, const std::string& what);

// All arrays of an .npz, keyed by name without the ".npy" suffix. Throws InputError naming
// the file (and entry) on anything unreadable.
std::map<std::string, Array> read_npz(const std::filesystem::path& path);

}  // namespace host3r::datagen::npz_lite
