#pragma once
// A minimal ZIP archive reader and writer (PKWARE APPNOTE 6.3): stored (method 0) and
// deflated (method 8) entries, ZIP64 sizes/offsets, CRC-32 checked on every read.
// Used by .npz files and torch zip checkpoints. No encryption, no multi-disk archives.
// The reader memory-maps the archive and validates the end-of-central-directory record,
// every central-directory entry and its local header (signatures, ranges, duplicate names)
// when opened; entry data is inflated and CRC-checked on read. Errors are core::InputError
// naming the archive and the entry.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/io/mapped_file.h"
#include "core/util/fs.h"

namespace host3r::core {

struct ZipEntry {
  std::string name;
  uint16_t method = 0;  // 0 stored, 8 deflate
  uint32_t crc32 = 0;
  uint64_t compressed_size = 0;
  uint64_t uncompressed_size = 0;
  uint64_t data_offset = 0;  // of the (compressed) data in the archive
};

class ZipReader {
 public:
  static ZipReader open(const fs::path& path);
  const fs::path& path() const { return map_.path(); }
  const std::vector<ZipEntry>& entries() const { return entries_; }
  // nullptr when absent.
  const ZipEntry* find(std::string_view name) const;
  // Inflated (or copied) bytes; size and CRC-32 checked.
  std::vector<uint8_t> read(const ZipEntry& entry) const;
  std::vector<uint8_t> read(std::string_view name) const;  // InputError when absent
  // Zero-copy view of a stored entry's bytes inside the mapping (CRC checked once per call).
  std::span<const uint8_t> stored_view(const ZipEntry& entry) const;

 private:
  MappedFile map_;
  std::vector<ZipEntry> entries_;
};

class ZipWriter {
 public:
  // compress: raw deflate (level 6); otherwise stored. Names must be unique.
  void add(const std::string& name, std::span<const uint8_t> bytes, bool compress = true);
  // Writes atomically. force_zip64 writes ZIP64 records even for small archives (for tests);
  // they are written anyway when a size or offset needs them.
  void write(const fs::path& path, bool force_zip64 = false) const;

 private:
  struct Item {
    std::string name;
    uint16_t method;
    uint32_t crc;
    uint64_t uncompressed_size;
    std::vector<uint8_t> data;  // as stored
  };
  std::vector<Item> items_;
};

uint32_t crc32_of(std::span<const uint8_t> bytes);

}  // namespace host3r::core
