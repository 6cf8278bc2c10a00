#include "core/io/npy.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>

namespace host3r::core {
namespace {

constexpr char kMagic[] = "\x93NUMPY";

// The header is a Python dict literal; this parser accepts exactly the subset numpy writes:
// string keys, and values that are strings, True/False or tuples of integers.
struct HeaderValue {
  enum Kind { kString, kBool, kTuple } kind = kString;
  std::string str;
  bool boolean = false;
  std::vector<int64_t> ints;
};

class DictParser {
 public:
  DictParser(std::string_view text, const std::string& source) : t_(text), source_(source) {}

  std::map<std::string, HeaderValue> parse() {
    std::map<std::string, HeaderValue> out;
    expect('{');
    while (true) {
      skip();
      if (peek() == '}') break;
      const std::string key = string_literal();
      expect(':');
      skip();
      if (out.count(key)) fail(fmt::format("duplicate key '{}'", key));
      out[key] = value();
      skip();
      if (peek() == ',') {
        ++p_;
        continue;
      }
      skip();
      if (peek() != '}') fail("expected ',' or '}'");
    }
    ++p_;
    return out;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw_input_error("{}: bad .npy header ({} at column {}): {}", source_, what, p_, std::string(t_));
  }
  void skip() {
    while (p_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[p_]))) ++p_;
  }
  char peek() const { return p_ < t_.size() ? t_[p_] : '\0'; }
  void expect(char c) {
    skip();
    if (peek() != c) fail(fmt::format("expected '{}'", c));
    ++p_;
  }
  std::string string_literal() {
    skip();
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted string");
    const size_t end = t_.find(q, p_ + 1);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string s(t_.substr(p_ + 1, end - p_ - 1));
    p_ = end + 1;
    return s;
  }
  HeaderValue value() {
    HeaderValue v;
    const char c = peek();
    if (c == '\'' || c == '"') {
      v.kind = HeaderValue::kString;
      v.str = string_literal();
    } else if (t_.substr(p_, 4) == "True") {
      v.kind = HeaderValue::kBool;
      v.boolean = true;
      p_ += 4;
    } else if (t_.substr(p_, 5) == "False") {
      v.kind = HeaderValue::kBool;
      p_ += 5;
    } else if (c == '(') {
      v.kind = HeaderValue::kTuple;
      ++p_;
      while (true) {
        skip();
        if (peek() == ')') break;
        size_t start = p_;
        while (p_ < t_.size() && std::isdigit(static_cast<unsigned char>(t_[p_]))) ++p_;
        if (start == p_) fail("expected a non-negative integer in the shape");
        // numpy 1.x may write Python 2 longs as "3L".
        const std::string digits(t_.substr(start, p_ - start));
        if (peek() == 'L') ++p_;
        if (digits.size() > 18) fail("shape entry too large");
        v.ints.push_back(std::stoll(digits));
        skip();
        if (peek() == ',') ++p_;
        else if (peek() != ')') fail("expected ',' or ')' in the shape");
      }
      ++p_;
    } else {
      fail("unsupported value (expected a string, True/False or a tuple)");
    }
    return v;
  }
  std::string_view t_;
  const std::string& source_;
  size_t p_ = 0;
};

struct Descr {
  DType dtype;
  bool big_endian;
};

std::optional<Descr> parse_descr(const std::string& d) {
  if (d.size() < 3) return std::nullopt;
  const char order = d[0];
  if (order != '<' && order != '>' && order != '|' && order != '=') return std::nullopt;
  const std::string code = d.substr(1);
  static const std::map<std::string, DType> kCodes = {
      {"b1", DType::kBool}, {"u1", DType::kU8},  {"i1", DType::kI8},  {"u2", DType::kU16},
      {"i2", DType::kI16},  {"u4", DType::kU32}, {"i4", DType::kI32}, {"u8", DType::kU64},
      {"i8", DType::kI64},  {"f2", DType::kF16}, {"f4", DType::kF32}, {"f8", DType::kF64},
  };
  const auto it = kCodes.find(code);
  if (it == kCodes.end()) return std::nullopt;
  return Descr{it->second, order == '>' && dtype_size(it->second) > 1};
}

std::string descr_of(DType t) {
  switch (t) {
    case DType::kBool: return "|b1";
    case DType::kU8: return "|u1";
    case DType::kI8: return "|i1";
    case DType::kU16: return "<u2";
    case DType::kI16: return "<i2";
    case DType::kU32: return "<u4";
    case DType::kI32: return "<i4";
    case DType::kU64: return "<u8";
    case DType::kI64: return "<i8";
    case DType::kF16: return "<f2";
    case DType::kF32: return "<f4";
    case DType::kF64: return "<f8";
    case DType::kBF16: break;
  }
  HOST3R_CHECK_MSG(false, ".npy has no bf16 dtype");
  return {};
}

}  // namespace

// Fortran (column-major) data -> C order: element (i0..ik) sits at sum i_j * prod_{l<j} n_l.
std::vector<uint8_t> fortran_to_c_order(const std::vector<uint8_t>& in, const std::vector<int64_t>& shape, size_t elem) {
  const size_t rank = shape.size();
  if (rank < 2) return in;
  std::vector<uint8_t> out(in.size());
  const uint64_t n = *shape_numel(shape);
  // Per axis: {C-order index, Fortran stride}; one vector (two trip a GCC 12 -Wfree-nonheap-object false positive).
  std::vector<std::pair<int64_t, uint64_t>> axis(rank);
  uint64_t s = 1;
  for (size_t j = 0; j < rank; ++j) {
    axis[j] = {0, s};
    s *= uint64_t(shape[j]);
  }
  for (uint64_t c = 0; c < n; ++c) {
    uint64_t f = 0;
    for (const auto& [i, stride] : axis) f += uint64_t(i) * stride;
    std::memcpy(out.data() + c * elem, in.data() + f * elem, elem);
    for (size_t j = rank; j-- > 0;) {  // advance the C-order index, last axis fastest
      if (++axis[j].first < shape[j]) break;
      axis[j].first = 0;
    }
  }
  return out;
}

void byteswap_elements(std::vector<uint8_t>& data, size_t elem) {
  for (size_t i = 0; i + elem <= data.size(); i += elem) {
    std::reverse(data.begin() + std::ptrdiff_t(i), data.begin() + std::ptrdiff_t(i + elem));
  }
}

std::optional<DType> npy_dtype_from_descr(const std::string& descr, bool* big_endian) {
  const auto d = parse_descr(descr);
  if (!d) return std::nullopt;
  if (big_endian) *big_endian = d->big_endian;
  return d->dtype;
}

void NpyArray::check_shape(std::span<const int64_t> expected) const {
  if (!std::equal(shape.begin(), shape.end(), expected.begin(), expected.end())) {
    throw_input_error("{}: array has shape {}, expected {}", source, shape_string(shape), shape_string(expected));
  }
}

NpyArray parse_npy(std::span<const uint8_t> bytes, const std::string& source) {
  if (bytes.size() < 10 || std::memcmp(bytes.data(), kMagic, 6) != 0) {
    throw_input_error("{}: not a .npy file (bad magic; expected \\x93NUMPY)", source);
  }
  const int major = bytes[6];
  const int minor = bytes[7];
  size_t header_len = 0, header_start = 0;
  if (major == 1) {
    header_len = size_t(bytes[8]) | size_t(bytes[9]) << 8;
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw_input_error("{}: truncated .npy header", source);
    header_len = size_t(bytes[8]) | size_t(bytes[9]) << 8 | size_t(bytes[10]) << 16 | size_t(bytes[11]) << 24;
    header_start = 12;
  } else {
    throw_input_error("{}: unsupported .npy format version {}.{} (expected 1.0, 2.0 or 3.0)", source, major, minor);
  }
  if (header_len > bytes.size() - header_start) {
    throw_input_error("{}: truncated .npy file (header of {} bytes, file has {})", source, header_len, bytes.size());
  }
  const std::string_view text(reinterpret_cast<const char*>(bytes.data() + header_start), header_len);
  auto dict = DictParser(text, source).parse();
  for (const char* key : {"descr", "fortran_order", "shape"}) {
    if (!dict.count(key)) throw_input_error("{}: .npy header lacks '{}': {}", source, key, std::string(text));
  }
  if (dict.size() != 3) throw_input_error("{}: .npy header has extra keys: {}", source, std::string(text));
  const auto& descr = dict["descr"];
  const auto& fortran = dict["fortran_order"];
  const auto& shape = dict["shape"];
  if (descr.kind != HeaderValue::kString) throw_input_error("{}: .npy 'descr' is not a string (structured dtypes are not supported)", source);
  if (fortran.kind != HeaderValue::kBool) throw_input_error("{}: .npy 'fortran_order' is not True/False", source);
  if (shape.kind != HeaderValue::kTuple) throw_input_error("{}: .npy 'shape' is not a tuple", source);
  const auto d = parse_descr(descr.str);
  if (!d) {
    throw_input_error("{}: unsupported .npy dtype '{}' (supported: b1 u1 i1 u2 i2 u4 i4 u8 i8 f2 f4 f8)", source, descr.str);
  }
  NpyArray a;
  a.source = source;
  a.dtype = d->dtype;
  a.shape = shape.ints;
  const auto numel = shape_numel(a.shape);
  const size_t elem = dtype_size(a.dtype);
  const size_t data_start = header_start + header_len;
  const uint64_t have = bytes.size() - data_start;
  if (!numel || *numel > have / elem + 1) {
    throw_input_error("{}: .npy shape {} needs more data than the file holds ({} bytes)", source, shape_string(a.shape), have);
  }
  const uint64_t need = *numel * elem;
  if (have < need) {
    throw_input_error("{}: truncated .npy data: shape {} of {} needs {} bytes, the file has {}", source,
                      shape_string(a.shape), descr.str, need, have);
  }
  if (have > need) {
    throw_input_error("{}: .npy data has {} bytes, shape {} of {} needs {} ({} trailing bytes)", source, have,
                      shape_string(a.shape), descr.str, need, have - need);
  }
  a.data.assign(bytes.begin() + std::ptrdiff_t(data_start), bytes.end());
  if (d->big_endian) byteswap_elements(a.data, elem);
  if (fortran.boolean) a.data = fortran_to_c_order(a.data, a.shape, elem);
  if (a.dtype == DType::kBool) {
    for (uint8_t v : a.data) {
      if (v > 1) throw_input_error("{}: .npy bool array holds the byte {} (expected 0 or 1)", source, v);
    }
  }
  return a;
}

NpyArray read_npy(const fs::path& path) { return parse_npy(read_file_bytes(path), path.string()); }

std::vector<uint8_t> encode_npy(const NpyArray& a) {
  HOST3R_CHECK_MSG(a.data.size() == a.numel() * dtype_size(a.dtype), "npy array: {} bytes for shape {} of {}",
                   a.data.size(), shape_string(a.shape), dtype_name(a.dtype));
  std::string shape = "(";
  for (size_t i = 0; i < a.shape.size(); ++i) shape += fmt::format("{}, ", a.shape[i]);
  if (a.shape.size() > 1) shape.resize(shape.size() - 2);
  else if (a.shape.size() == 1) shape.resize(shape.size() - 1);
  shape += ")";
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}", descr_of(a.dtype), shape);
  const bool v2 = header.size() + 11 > 65535;
  const size_t prefix = v2 ? 12 : 10;
  const size_t total = (prefix + header.size() + 1 + 63) / 64 * 64;
  header.append(total - prefix - header.size() - 1, ' ');
  header += '\n';
  std::vector<uint8_t> out(kMagic, kMagic + 6);
  out.push_back(v2 ? 2 : 1);
  out.push_back(0);
  const size_t n = header.size();
  out.push_back(uint8_t(n));
  out.push_back(uint8_t(n >> 8));
  if (v2) {
    out.push_back(uint8_t(n >> 16));
    out.push_back(uint8_t(n >> 24));
  }
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), a.data.begin(), a.data.end());
  return out;
}

void write_npy(const fs::path& path, const NpyArray& array) { write_file_atomic(path, encode_npy(array)); }

NpzFile NpzFile::open(const fs::path& path) {
  NpzFile f;
  f.zip_ = ZipReader::open(path);
  for (const auto& e : f.zip_.entries()) {
    if (!e.name.ends_with(".npy")) {
      throw_input_error("{}: .npz entry '{}' is not a .npy file", path.string(), e.name);
    }
    f.names_.push_back(e.name.substr(0, e.name.size() - 4));
  }
  return f;
}

bool NpzFile::contains(const std::string& name) const {
  return std::find(names_.begin(), names_.end(), name) != names_.end();
}

NpyArray NpzFile::read(const std::string& name) const {
  const ZipEntry* e = zip_.find(name + ".npy");
  if (e == nullptr) {
    throw_input_error("{}: no array '{}' (the archive has: {})", path().string(), name, fmt::join(names_, ", "));
  }
  return parse_npy(zip_.read(*e), path().string() + ":" + name);
}

void NpzWriter::add(const std::string& name, const NpyArray& array) {
  for (const auto& [n, bytes] : entries_) HOST3R_CHECK_MSG(n != name, "npz array '{}' added twice", name);
  entries_.emplace_back(name, encode_npy(array));
}

void NpzWriter::write(const fs::path& path, bool compress) const {
  ZipWriter zip;
  for (const auto& [name, bytes] : entries_) zip.add(name + ".npy", bytes, compress);
  zip.write(path);
}

}  // namespace host3r::core
