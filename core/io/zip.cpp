#include "core/io/zip.h"

#include <zlib.h>

#include <algorithm>
#include <limits>
#include <unordered_set>

#include "core/util/check.h"

namespace host3r::core {
namespace {

constexpr uint32_t kLocalSig = 0x04034b50;
constexpr uint32_t kCentralSig = 0x02014b50;
constexpr uint32_t kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50;
constexpr uint32_t kZip64LocatorSig = 0x07064b50;
constexpr uint32_t k32Max = 0xffffffffu;

struct Cursor {
  std::span<const uint8_t> bytes;
  uint64_t pos;
  const std::string& file;
  const char* what;
  void need(uint64_t n) const {
    if (pos > bytes.size() || n > bytes.size() - pos) {
      throw_input_error("{}: corrupt zip: {} at offset {} runs past the end of the file ({} bytes)", file, what, pos,
                        bytes.size());
    }
  }
  uint64_t le(int n) {
    need(uint64_t(n));
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | bytes[pos + uint64_t(i)];
    pos += uint64_t(n);
    return v;
  }
  uint16_t u16() { return uint16_t(le(2)); }
  uint32_t u32() { return uint32_t(le(4)); }
  uint64_t u64() { return le(8); }
};

void put(std::vector<uint8_t>& out, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

std::vector<uint8_t> deflate_raw(std::span<const uint8_t> in) {
  z_stream s{};
  HOST3R_CHECK(deflateInit2(&s, 6, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  std::vector<uint8_t> out(deflateBound(&s, uLong(in.size())) + 16);
  s.next_in = const_cast<Bytef*>(in.data());
  s.avail_in = uInt(in.size());
  s.next_out = out.data();
  s.avail_out = uInt(out.size());
  const int rc = deflate(&s, Z_FINISH);
  HOST3R_CHECK_MSG(rc == Z_STREAM_END, "deflate failed ({})", rc);
  out.resize(s.total_out);
  deflateEnd(&s);
  return out;
}

}  // namespace

uint32_t crc32_of(std::span<const uint8_t> bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  size_t done = 0;
  while (done < bytes.size()) {  // zlib takes uInt lengths
    const size_t n = std::min<size_t>(bytes.size() - done, 1u << 30);
    crc = crc32(crc, bytes.data() + done, uInt(n));
    done += n;
  }
  return uint32_t(crc);
}

ZipReader ZipReader::open(const fs::path& path) {
  ZipReader z;
  z.map_ = MappedFile(path);
  const std::string file = path.string();
  const auto bytes = z.map_.bytes();
  if (bytes.size() < 22) throw_input_error("{}: not a zip archive (only {} bytes, no end-of-central-directory record)", file, bytes.size());
  // The end record sits in the last 22 + 65535 (max comment) bytes.
  int64_t eocd = -1;
  const int64_t lowest = std::max<int64_t>(0, int64_t(bytes.size()) - 22 - 65535);
  for (int64_t p = int64_t(bytes.size()) - 22; p >= lowest; --p) {
    if (bytes[size_t(p)] == 0x50 && bytes[size_t(p) + 1] == 0x4b && bytes[size_t(p) + 2] == 0x05 && bytes[size_t(p) + 3] == 0x06) {
      eocd = p;
      break;
    }
  }
  if (eocd < 0) throw_input_error("{}: not a zip archive or truncated (no end-of-central-directory record)", file);
  Cursor c{bytes, uint64_t(eocd) + 4, file, "end-of-central-directory record"};
  const uint16_t disk = c.u16();
  const uint16_t cd_disk = c.u16();
  uint64_t entries_on_disk = c.u16();
  uint64_t total_entries = c.u16();
  uint64_t cd_size = c.u32();
  uint64_t cd_offset = c.u32();
  const uint16_t comment_len = c.u16();
  if (uint64_t(eocd) + 22 + comment_len > bytes.size()) throw_input_error("{}: corrupt zip: archive comment runs past the end", file);
  bool zip64 = false;
  if (eocd >= 20) {
    Cursor l{bytes, uint64_t(eocd) - 20, file, "zip64 locator"};
    if (l.u32() == kZip64LocatorSig) {
      l.u32();  // disk with the zip64 end record
      const uint64_t end64 = l.u64();
      Cursor e{bytes, end64, file, "zip64 end-of-central-directory record"};
      if (e.u32() != kZip64EndSig) throw_input_error("{}: corrupt zip: bad zip64 end-of-central-directory signature at offset {}", file, end64);
      e.u64();  // record size
      e.u16();  // version made by
      e.u16();  // version needed
      e.u32();  // disk
      e.u32();  // cd disk
      entries_on_disk = e.u64();
      total_entries = e.u64();
      cd_size = e.u64();
      cd_offset = e.u64();
      zip64 = true;
    }
  }
  if (!zip64 && (disk != 0 || cd_disk != 0)) throw_input_error("{}: multi-disk zip archives are not supported", file);
  if (entries_on_disk != total_entries) throw_input_error("{}: multi-disk zip archives are not supported", file);
  if (cd_offset > bytes.size() || cd_size > bytes.size() - cd_offset) {
    throw_input_error("{}: corrupt zip: central directory [{}, +{}) lies outside the {}-byte file (truncated?)", file,
                      cd_offset, cd_size, bytes.size());
  }
  Cursor cd{bytes, cd_offset, file, "central directory entry"};
  std::unordered_set<std::string> names;
  for (uint64_t i = 0; i < total_entries; ++i) {
    const uint64_t entry_pos = cd.pos;
    if (cd.pos >= cd_offset + cd_size || cd.u32() != kCentralSig) {
      throw_input_error("{}: corrupt zip: central directory entry {} at offset {} has a bad signature", file, i, entry_pos);
    }
    cd.u16();  // version made by
    cd.u16();  // version needed
    const uint16_t flags = cd.u16();
    ZipEntry e;
    e.method = cd.u16();
    cd.u32();  // time, date
    e.crc32 = cd.u32();
    e.compressed_size = cd.u32();
    e.uncompressed_size = cd.u32();
    const uint16_t name_len = cd.u16();
    const uint16_t extra_len = cd.u16();
    const uint16_t comment = cd.u16();
    cd.u16();  // disk start
    cd.u16();  // internal attributes
    cd.u32();  // external attributes
    uint64_t local_offset = cd.u32();
    cd.need(name_len);
    e.name.assign(reinterpret_cast<const char*>(bytes.data() + cd.pos), name_len);
    cd.pos += name_len;
    cd.need(extra_len);
    const uint64_t extra_end = cd.pos + extra_len;
    while (cd.pos + 4 <= extra_end) {
      const uint16_t id = cd.u16();
      const uint16_t size = cd.u16();
      const uint64_t field_end = cd.pos + size;
      if (field_end > extra_end) throw_input_error("{}: corrupt zip: extra field of '{}' overruns", file, e.name);
      if (id == 0x0001) {
        auto take = [&](uint64_t& v) {
          if (v == k32Max) {
            if (cd.pos + 8 > field_end) throw_input_error("{}: corrupt zip: short zip64 extra field for '{}'", file, e.name);
            v = cd.u64();
          }
        };
        take(e.uncompressed_size);
        take(e.compressed_size);
        take(local_offset);
      }
      cd.pos = field_end;
    }
    cd.pos = extra_end;
    cd.need(comment);
    cd.pos += comment;
    if (flags & 1) throw_input_error("{}: zip entry '{}' is encrypted (not supported)", file, e.name);
    if (e.method != 0 && e.method != 8) {
      throw_input_error("{}: zip entry '{}' uses compression method {} (supported: 0 stored, 8 deflate)", file, e.name, e.method);
    }
    if (e.method == 0 && e.compressed_size != e.uncompressed_size) {
      throw_input_error("{}: corrupt zip: stored entry '{}' has compressed size {} != size {}", file, e.name,
                        e.compressed_size, e.uncompressed_size);
    }
    if (!names.insert(e.name).second) throw_input_error("{}: zip archive has the entry '{}' twice", file, e.name);
    Cursor lh{bytes, local_offset, file, "local file header"};
    if (lh.u32() != kLocalSig) {
      throw_input_error("{}: corrupt zip: entry '{}' has a bad local header signature at offset {}", file, e.name, local_offset);
    }
    lh.pos = local_offset + 26;
    const uint16_t lname = lh.u16();
    const uint16_t lextra = lh.u16();
    e.data_offset = local_offset + 30 + lname + lextra;
    if (e.data_offset > bytes.size() || e.compressed_size > bytes.size() - e.data_offset) {
      throw_input_error("{}: corrupt zip: data of entry '{}' ({} bytes at offset {}) runs past the end of the {}-byte file (truncated?)",
                        file, e.name, e.compressed_size, e.data_offset, bytes.size());
    }
    z.entries_.push_back(std::move(e));
  }
  return z;
}

const ZipEntry* ZipReader::find(std::string_view name) const {
  for (const auto& e : entries_) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::vector<uint8_t> ZipReader::read(std::string_view name) const {
  const ZipEntry* e = find(name);
  if (e == nullptr) throw_input_error("{}: zip archive has no entry '{}'", path().string(), name);
  return read(*e);
}

std::span<const uint8_t> ZipReader::stored_view(const ZipEntry& e) const {
  HOST3R_CHECK(e.method == 0);
  const auto view = map_.bytes().subspan(e.data_offset, e.compressed_size);
  if (crc32_of(view) != e.crc32) {
    throw_input_error("{}: zip entry '{}' fails its CRC-32 check (corrupt data)", path().string(), e.name);
  }
  return view;
}

std::vector<uint8_t> ZipReader::read(const ZipEntry& e) const {
  const std::string file = path().string();
  const auto src = map_.bytes().subspan(e.data_offset, e.compressed_size);
  std::vector<uint8_t> out;
  if (e.method == 0) {
    out.assign(src.begin(), src.end());
  } else {
    // Deflate expands at most 1032:1, so a larger stated size is refused outright; below that
    // the buffer grows with what actually inflates (from a few times the compressed size) rather
    // than being taken at the stated size, so a header that lies costs no more than its data.
    if (e.uncompressed_size > 1032 * uint64_t(src.size()) + 64)
      throw_input_error("{}: zip entry '{}' states {} bytes, more than its {} deflated bytes can hold", file, e.name,
                        e.uncompressed_size, src.size());
    // One spare byte: zlib rejects a null output pointer, and it exposes streams longer than stated.
    const uint64_t capacity = e.uncompressed_size + 1;
    out.resize(std::min<uint64_t>(capacity, std::max<uint64_t>(uint64_t(1) << 20, 4 * uint64_t(src.size()))));
    z_stream s{};
    HOST3R_CHECK(inflateInit2(&s, -15) == Z_OK);
    s.next_in = const_cast<Bytef*>(src.data());
    uint64_t in_left = src.size();
    int rc = Z_OK;
    do {
      if (s.avail_in == 0 && in_left > 0) {
        s.avail_in = uInt(std::min<uint64_t>(in_left, 1u << 30));
        in_left -= s.avail_in;
      }
      if (s.avail_out == 0) {
        const uint64_t done = s.total_out;
        if (done == out.size() && out.size() < capacity) out.resize(std::min<uint64_t>(capacity, 2 * out.size()));
        s.next_out = out.data() + done;
        s.avail_out = uInt(std::min<uint64_t>(out.size() - done, 1u << 30));
        if (s.avail_out == 0) break;  // the stated size plus the spare byte is full
      }
      rc = inflate(&s, Z_NO_FLUSH);
    } while (rc == Z_OK);
    const uint64_t out_left = out.size() - s.total_out;
    if (rc == Z_OK) rc = Z_BUF_ERROR;
    const uint64_t out_done = s.total_out;
    const bool overflow = rc == Z_BUF_ERROR && out.size() == capacity && out_left == 0;
    const std::string msg = s.msg ? s.msg
                            : overflow ? fmt::format("inflates to more than the stated {} bytes", e.uncompressed_size)
                            : rc == Z_BUF_ERROR ? "stream ends early" : "inflate error";
    inflateEnd(&s);
    if (rc != Z_STREAM_END) throw_input_error("{}: zip entry '{}' has corrupt deflate data ({})", file, e.name, msg);
    out.resize(out_done);
    if (out_done != e.uncompressed_size) {
      throw_input_error("{}: zip entry '{}' inflates to {} bytes, expected {}", file, e.name, out_done, e.uncompressed_size);
    }
  }
  if (crc32_of(out) != e.crc32) throw_input_error("{}: zip entry '{}' fails its CRC-32 check (corrupt data)", file, e.name);
  return out;
}

void ZipWriter::add(const std::string& name, std::span<const uint8_t> bytes, bool compress) {
  HOST3R_CHECK_MSG(!name.empty() && name.size() < 0xffff, "bad zip entry name '{}'", name);
  for (const auto& it : items_) HOST3R_CHECK_MSG(it.name != name, "zip entry '{}' added twice", name);
  Item item{name, uint16_t(compress ? 8 : 0), crc32_of(bytes), bytes.size(), {}};
  if (compress) {
    item.data = deflate_raw(bytes);
    if (item.data.size() >= bytes.size()) {  // incompressible: store instead
      item.method = 0;
      item.data.assign(bytes.begin(), bytes.end());
    }
  } else {
    item.data.assign(bytes.begin(), bytes.end());
  }
  items_.push_back(std::move(item));
}

void ZipWriter::write(const fs::path& path, bool force_zip64) const {
  std::vector<uint8_t> out;
  std::vector<uint8_t> cd;
  bool any64 = force_zip64;
  // Fixed DOS date 1980-01-01 00:00 keeps archives byte-identical across runs.
  constexpr uint16_t kDosTime = 0, kDosDate = (0 << 9) | (1 << 5) | 1;
  for (const auto& it : items_) {
    const uint64_t offset = out.size();
    const bool big = force_zip64 || it.data.size() >= k32Max || it.uncompressed_size >= k32Max || offset >= k32Max;
    any64 = any64 || big;
    put(out, kLocalSig, 4);
    put(out, big ? 45 : 20, 2);
    put(out, 0, 2);
    put(out, it.method, 2);
    put(out, kDosTime, 2);
    put(out, kDosDate, 2);
    put(out, it.crc, 4);
    put(out, big ? k32Max : it.data.size(), 4);
    put(out, big ? k32Max : it.uncompressed_size, 4);
    put(out, it.name.size(), 2);
    put(out, big ? 20 : 0, 2);
    out.insert(out.end(), it.name.begin(), it.name.end());
    if (big) {
      put(out, 0x0001, 2);
      put(out, 16, 2);
      put(out, it.uncompressed_size, 8);
      put(out, it.data.size(), 8);
    }
    out.insert(out.end(), it.data.begin(), it.data.end());

    put(cd, kCentralSig, 4);
    put(cd, big ? 45 : 20, 2);
    put(cd, big ? 45 : 20, 2);
    put(cd, 0, 2);
    put(cd, it.method, 2);
    put(cd, kDosTime, 2);
    put(cd, kDosDate, 2);
    put(cd, it.crc, 4);
    put(cd, big ? k32Max : it.data.size(), 4);
    put(cd, big ? k32Max : it.uncompressed_size, 4);
    put(cd, it.name.size(), 2);
    put(cd, big ? 28 : 0, 2);
    put(cd, 0, 2);
    put(cd, 0, 2);
    put(cd, 0, 2);
    put(cd, 0, 4);
    put(cd, big ? k32Max : offset, 4);
    cd.insert(cd.end(), it.name.begin(), it.name.end());
    if (big) {
      put(cd, 0x0001, 2);
      put(cd, 24, 2);
      put(cd, it.uncompressed_size, 8);
      put(cd, it.data.size(), 8);
      put(cd, offset, 8);
    }
  }
  const uint64_t cd_offset = out.size();
  out.insert(out.end(), cd.begin(), cd.end());
  const uint64_t n = items_.size();
  any64 = any64 || n >= 0xffff || cd_offset >= k32Max || cd.size() >= k32Max;
  if (any64) {
    const uint64_t end64 = out.size();
    put(out, kZip64EndSig, 4);
    put(out, 44, 8);
    put(out, 45, 2);
    put(out, 45, 2);
    put(out, 0, 4);
    put(out, 0, 4);
    put(out, n, 8);
    put(out, n, 8);
    put(out, cd.size(), 8);
    put(out, cd_offset, 8);
    put(out, kZip64LocatorSig, 4);
    put(out, 0, 4);
    put(out, end64, 8);
    put(out, 1, 4);
  }
  put(out, kEndSig, 4);
  put(out, 0, 2);
  put(out, 0, 2);
  put(out, any64 ? 0xffff : n, 2);
  put(out, any64 ? 0xffff : n, 2);
  put(out, any64 ? k32Max : cd.size(), 4);
  put(out, any64 ? k32Max : cd_offset, 4);
  put(out, 0, 2);
  write_file_atomic(path, out);
}

}  // namespace host3r::core
