#pragma once
// A read-only memory map of a whole file (RAII: unmapped and closed on destruction).
// Movable, not copyable. An empty file maps to an empty span.
#include <cstdint>
#include <span>

#include "core/util/fs.h"

namespace host3r::core {

class MappedFile {
 public:
  MappedFile() = default;
  // Throws InputError naming the path if it cannot be opened or mapped.
  explicit MappedFile(const fs::path& path);
  ~MappedFile();
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::span<const uint8_t> bytes() const { return {data_, size_}; }
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }
  const fs::path& path() const { return path_; }

 private:
  void reset();
  fs::path path_;
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace host3r::core
