#include "datagen/npz_lite.h"

#include <zlib.h>

#include <cstring>
#include <numeric>

#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::datagen::npz_lite {

int64_t Array::size() const {
  return std::accumulate(shape.begin(), shape.end(), int64_t{1}, std::multiplies<>());
}

namespace {

uint64_t read_le(const uint8_t* p, int bytes) {
  uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// Value of 'key': in a numpy header dict like "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }".
std::string header_field(const std::string& header, const std::string& key, const std::string& what) {
  const size_t k = header.find("'" + key + "'");
  if (k == std::string::npos) core::throw_input_error("{}: npy header has no '{}': {}", what, key, header);
  size_t p = header.find(':', k);
  if (p == std::string::npos) core::throw_input_error("{}: bad npy header: {}", what, header);
  ++p;
  while (p < header.size() && header[p] == ' ') ++p;
  size_t end = p;
  if (header[p] == '(') {
    end = header.find(')', p);
    if (end == std::string::npos) core::throw_input_error("{}: bad npy shape in header: {}", what, header);
    return header.substr(p, end - p + 1);
  }
  if (header[p] == '\'') {
    end = header.find('\'', p + 1);
    if (end == std::string::npos) core::throw_input_error("{}: bad npy header: {}", what, header);
    return header.substr(p + 1, end - p - 1);
  }
  while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  return header.substr(p, end - p);
}

}  // namespace

Array parse_npy(std::span<const uint8_t> bytes, const std::string& what) {
  static const uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (bytes.size() < 10 || std::memcmp(bytes.data(), kMagic, 6) != 0)
    core::throw_input_error("{}: not an .npy array (bad magic)", what);
  const int major = bytes[6];
  if (major < 1 || major > 3) core::throw_input_error("{}: npy format version {} (expected 1..3)", what, major);
  const size_t len_bytes = major == 1 ? 2 : 4;
  const size_t header_len = read_le(bytes.data() + 8, static_cast<int>(len_bytes));
  const size_t data_start = 8 + len_bytes + header_len;
  if (data_start > bytes.size()) core::throw_input_error("{}: npy header runs past the end", what);
  const std::string header(reinterpret_cast<const char*>(bytes.data() + 8 + len_bytes), header_len);

  const std::string descr = header_field(header, "descr", what);
  const std::string fortran = header_field(header, "fortran_order", what);
  const std::string shape_text = header_field(header, "shape", what);
  if (descr.size() < 3 || (descr[0] != '<' && descr[0] != '|'))
    core::throw_input_error("{}: dtype '{}' (expected little-endian numbers like '<f8')", what, descr);
  const char kind = descr[1];
  const int item = std::atoi(descr.c_str() + 2);
  const bool ok_kind = (kind == 'f' && (item == 4 || item == 8)) ||
                       ((kind == 'i' || kind == 'u') && (item == 1 || item == 2 || item == 4 || item == 8)) ||
                       (kind == 'b' && item == 1);
  if (!ok_kind) core::throw_input_error("{}: unsupported dtype '{}' (expected f4, f8, i*, u* or b1)", what, descr);

  Array a;
  {
    std::string s = shape_text.substr(1, shape_text.size() - 2);
    size_t p = 0;
    while (p < s.size()) {
      while (p < s.size() && (s[p] == ' ' || s[p] == ',')) ++p;
      if (p >= s.size()) break;
      char* end = nullptr;
      const long long d = std::strtoll(s.c_str() + p, &end, 10);
      if (end == s.c_str() + p || d < 0) core::throw_input_error("{}: bad shape '{}'", what, shape_text);
      a.shape.push_back(d);
      p = static_cast<size_t>(end - s.c_str());
    }
  }
  const int64_t count = a.size();
  if (bytes.size() - data_start < static_cast<size_t>(count) * item)
    core::throw_input_error("{}: {} values of {} bytes expected, only {} bytes present", what, count, item,
                            bytes.size() - data_start);
  a.values.resize(count);
  const uint8_t* p = bytes.data() + data_start;
  for (int64_t i = 0; i < count; ++i, p += item) {
    double v = 0;
    if (kind == 'f' && item == 8) {
      const uint64_t u = read_le(p, 8);
      std::memcpy(&v, &u, 8);
    } else if (kind == 'f') {
      const uint32_t u = static_cast<uint32_t>(read_le(p, 4));
      float f;
      std::memcpy(&f, &u, 4);
      v = f;
    } else if (kind == 'i') {
      const uint64_t u = read_le(p, item);
      const int shift = 64 - 8 * item;
      v = static_cast<double>(static_cast<int64_t>(u << shift) >> shift);
    } else {
      v = static_cast<double>(read_le(p, item));
    }
    a.values[i] = v;
  }
  if (fortran == "True" && a.shape.size() > 1) {
    // Fortran order: the first index varies fastest. Reorder into C order.
    std::vector<double> c(count);
    const size_t nd = a.shape.size();
    std::vector<int64_t> idx(nd, 0);
    for (int64_t f = 0; f < count; ++f) {
      int64_t offset = 0;
      for (size_t d = 0; d < nd; ++d) offset = offset * a.shape[d] + idx[d];
      c[offset] = a.values[f];
      for (size_t d = 0; d < nd; ++d) {
        if (++idx[d] < a.shape[d]) break;
        idx[d] = 0;
      }
    }
    a.values = std::move(c);
  } else if (fortran != "False" && fortran != "True") {
    core::throw_input_error("{}: bad fortran_order '{}'", what, fortran);
  }
  return a;
}

std::map<std::string, Array> read_npz(const std::filesystem::path& path) {
  const std::vector<uint8_t> zip = core::read_file_bytes(path);
  const std::string file = path.string();
  // End of central directory: signature 0x06054b50 within the last 64 KiB + 22 bytes.
  if (zip.size() < 22) core::throw_input_error("{}: not a zip/npz file (too short)", file);
  size_t eocd = std::string::npos;
  for (size_t i = zip.size() - 22 + 1; i-- > 0 && zip.size() - i <= 65557;) {
    if (read_le(&zip[i], 4) == 0x06054b50) {
      eocd = i;
      break;
    }
  }
  if (eocd == std::string::npos) core::throw_input_error("{}: not a zip/npz file (no end of central directory)", file);
  uint64_t entries = read_le(&zip[eocd + 10], 2);
  uint64_t cd_offset = read_le(&zip[eocd + 16], 4);
  if (cd_offset == 0xFFFFFFFFu || entries == 0xFFFFu) {
    // Zip64 end of central directory locator sits just before.
    if (eocd < 20 || read_le(&zip[eocd - 20], 4) != 0x07064b50)
      core::throw_input_error("{}: zip64 archive without a zip64 locator", file);
    const uint64_t z64 = read_le(&zip[eocd - 20 + 8], 8);
    if (z64 + 56 > zip.size() || read_le(&zip[z64], 4) != 0x06064b50)
      core::throw_input_error("{}: bad zip64 end of central directory", file);
    entries = read_le(&zip[z64 + 32], 8);
    cd_offset = read_le(&zip[z64 + 48], 8);
  }
  std::map<std::string, Array> out;
  size_t p = cd_offset;
  for (uint64_t e = 0; e < entries; ++e) {
    if (p + 46 > zip.size() || read_le(&zip[p], 4) != 0x02014b50)
      core::throw_input_error("{}: corrupt central directory (entry {})", file, e);
    const int method = static_cast<int>(read_le(&zip[p + 10], 2));
    uint64_t comp_size = read_le(&zip[p + 20], 4);
    uint64_t raw_size = read_le(&zip[p + 24], 4);
    const size_t name_len = read_le(&zip[p + 28], 2), extra_len = read_le(&zip[p + 30], 2),
                 comment_len = read_le(&zip[p + 32], 2);
    uint64_t local = read_le(&zip[p + 42], 4);
    if (p + 46 + name_len + extra_len > zip.size()) core::throw_input_error("{}: corrupt central directory", file);
    std::string name(reinterpret_cast<const char*>(&zip[p + 46]), name_len);
    // Zip64 extended information: the 0xFFFFFFFF fields, in order, as 8-byte values.
    for (size_t x = p + 46 + name_len; x + 4 <= p + 46 + name_len + extra_len;) {
      const uint64_t id = read_le(&zip[x], 2), len = read_le(&zip[x + 2], 2);
      if (id == 0x0001) {
        size_t q = x + 4;
        if (raw_size == 0xFFFFFFFFu) raw_size = read_le(&zip[q], 8), q += 8;
        if (comp_size == 0xFFFFFFFFu) comp_size = read_le(&zip[q], 8), q += 8;
        if (local == 0xFFFFFFFFu) local = read_le(&zip[q], 8);
      }
      x += 4 + len;
    }
    p += 46 + name_len + extra_len + comment_len;
    const std::string what = fmt::format("{}: '{}'", file, name);
    if (local + 30 > zip.size() || read_le(&zip[local], 4) != 0x04034b50)
      core::throw_input_error("{}: bad local header", what);
    const size_t data = local + 30 + read_le(&zip[local + 26], 2) + read_le(&zip[local + 28], 2);
    if (data + comp_size > zip.size()) core::throw_input_error("{}: entry runs past the end of the file", what);
    std::vector<uint8_t> raw;
    if (method == 0) {
      raw.assign(zip.begin() + static_cast<long>(data), zip.begin() + static_cast<long>(data + comp_size));
    } else if (method == 8) {
      raw.resize(raw_size);
      z_stream zs{};
      if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) core::throw_input_error("{}: zlib init failed", what);
      zs.next_in = const_cast<Bytef*>(&zip[data]);
      zs.avail_in = static_cast<uInt>(comp_size);
      zs.next_out = raw.data();
      zs.avail_out = static_cast<uInt>(raw.size());
      const int rc = inflate(&zs, Z_FINISH);
      const uint64_t produced = zs.total_out;
      inflateEnd(&zs);
      if (rc != Z_STREAM_END || produced != raw_size)
        core::throw_input_error("{}: corrupt deflate data (zlib {}, {} of {} bytes)", what, rc, produced, raw_size);
    } else {
      core::throw_input_error("{}: zip compression method {} (expected 0 stored or 8 deflate)", what, method);
    }
    if (name.ends_with(".npy")) name.resize(name.size() - 4);
    if (out.count(name)) core::throw_input_error("{}: duplicate entry", what);
    out.emplace(name, parse_npy(raw, what));
  }
  return out;
}

}  // namespace host3r::datagen::npz_lite
