#include "core/io/hdf5.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mutex>

#include "core/util/check.h"
#include "core/util/log.h"

// ASan builds (the sanitizer preset, the fuzz preset): the probe child clears the death callback.
#if defined(__SANITIZE_ADDRESS__)
#define HOST3R_SANITIZER_BUILD 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HOST3R_SANITIZER_BUILD 1
#endif
#endif
#ifndef HOST3R_SANITIZER_BUILD
#define HOST3R_SANITIZER_BUILD 0
#endif
#if HOST3R_SANITIZER_BUILD
#include <sanitizer/common_interface_defs.h>
#endif

namespace host3r::core::h5 {
namespace {

void init_library() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

// The most specific message on HDF5's error stack (then cleared), e.g. "truncated file: ...".
std::string take_h5_error() {
  std::string message;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* err, void* data) -> herr_t {
        if (n == 0 && err->desc != nullptr) *static_cast<std::string*>(data) = err->desc;
        return 0;
      },
      &message);
  H5Eclear2(H5E_DEFAULT);
  return message;
}

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  const std::string detail = take_h5_error();
  if (detail.empty()) throw_input_error("{}: {}", where, what);
  throw_input_error("{}: {} ({})", where, what, detail);
}

hid_t check_id(hid_t id, const std::string& where, const std::string& what) {
  if (id < 0) fail(where, what);
  return id;
}

void check_status(herr_t status, const std::string& where, const std::string& what) {
  if (status < 0) fail(where, what);
}

hid_t native_type(DType t) {
  switch (t) {
    case DType::kU8: return H5T_NATIVE_UINT8;
    case DType::kI8: return H5T_NATIVE_INT8;
    case DType::kU16: return H5T_NATIVE_UINT16;
    case DType::kI16: return H5T_NATIVE_INT16;
    case DType::kU32: return H5T_NATIVE_UINT32;
    case DType::kI32: return H5T_NATIVE_INT32;
    case DType::kU64: return H5T_NATIVE_UINT64;
    case DType::kI64: return H5T_NATIVE_INT64;
    case DType::kF32: return H5T_NATIVE_FLOAT;
    case DType::kF64: return H5T_NATIVE_DOUBLE;
    default: HOST3R_CHECK_MSG(false, "HDF5 datasets do not hold {}", dtype_name(t));
  }
  return H5I_INVALID_HID;
}

hid_t file_type(DType t) {
  switch (t) {
    case DType::kU8: return H5T_STD_U8LE;
    case DType::kI8: return H5T_STD_I8LE;
    case DType::kU16: return H5T_STD_U16LE;
    case DType::kI16: return H5T_STD_I16LE;
    case DType::kU32: return H5T_STD_U32LE;
    case DType::kI32: return H5T_STD_I32LE;
    case DType::kU64: return H5T_STD_U64LE;
    case DType::kI64: return H5T_STD_I64LE;
    case DType::kF32: return H5T_IEEE_F32LE;
    case DType::kF64: return H5T_IEEE_F64LE;
    default: HOST3R_CHECK_MSG(false, "HDF5 datasets do not hold {}", dtype_name(t));
  }
  return H5I_INVALID_HID;
}

// The DType of a stored numeric type, or nullopt (strings, compounds, enums, odd sizes).
std::optional<DType> dtype_from_h5(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  if (cls == H5T_INTEGER) {
    const bool is_signed = H5Tget_sign(type) == H5T_SGN_2;
    switch (size) {
      case 1: return is_signed ? DType::kI8 : DType::kU8;
      case 2: return is_signed ? DType::kI16 : DType::kU16;
      case 4: return is_signed ? DType::kI32 : DType::kU32;
      case 8: return is_signed ? DType::kI64 : DType::kU64;
      default: return std::nullopt;
    }
  }
  if (cls == H5T_FLOAT) {
    if (size == 4) return DType::kF32;
    if (size == 8) return DType::kF64;
  }
  return std::nullopt;
}

std::string h5_class_name(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_INTEGER: return fmt::format("integer ({} bytes)", H5Tget_size(type));
    case H5T_FLOAT: return fmt::format("float ({} bytes)", H5Tget_size(type));
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ENUM: return "enum";
    case H5T_ARRAY: return "array";
    case H5T_VLEN: return "vlen";
    case H5T_OPAQUE: return "opaque";
    case H5T_REFERENCE: return "reference";
    default: return "unknown";
  }
}

std::vector<int64_t> space_shape(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(size_t(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return std::vector<int64_t>(dims.begin(), dims.end());
}

Handle vlen_string_type() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

// Reads every string of an attribute (is_attr) or dataset, fixed or variable length.
std::vector<std::string> read_string_values(hid_t obj, bool is_attr, const std::string& where) {
  Handle type(is_attr ? H5Aget_type(obj) : H5Dget_type(obj), H5Tclose);
  Handle space(is_attr ? H5Aget_space(obj) : H5Dget_space(obj), H5Sclose);
  check_id(type.get(), where, "cannot read the type");
  check_id(space.get(), where, "cannot read the shape");
  if (H5Tget_class(type.get()) != H5T_STRING) fail(where, fmt::format("has type {}, expected string", h5_class_name(type.get())));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<std::string> out;
  if (n <= 0) return out;
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem = vlen_string_type();
    std::vector<char*> ptrs(size_t(n), nullptr);
    const herr_t st = is_attr ? H5Aread(obj, mem.get(), ptrs.data())
                              : H5Dread(obj, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data());
    check_status(st, where, "cannot read strings");
    for (char* p : ptrs) out.emplace_back(p ? p : "");
    H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, ptrs.data());
  } else {
    const size_t size = H5Tget_size(type.get());
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), size);
    H5Tset_strpad(mem.get(), H5T_STR_NULLPAD);
    std::vector<char> buf(size * size_t(n));
    const herr_t st = is_attr ? H5Aread(obj, mem.get(), buf.data())
                              : H5Dread(obj, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
    check_status(st, where, "cannot read strings");
    for (hssize_t i = 0; i < n; ++i) {
      const char* p = buf.data() + size_t(i) * size;
      out.emplace_back(p, strnlen(p, size));
    }
  }
  return out;
}

Handle link_create_props() {
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  return lcpl;
}

Handle file_access_props() {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  return fapl;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::reset() {
  if (id_ >= 0 && closer_ != nullptr) {
    closer_(id_);
    H5Eclear2(H5E_DEFAULT);  // closing an object its file already closed is harmless
  }
  id_ = H5I_INVALID_HID;
}

// ---------------------------------------------------------------------------------------------
std::string Node::where(const std::string& child) const {
  if (child.empty()) return file_ + ":" + path_;
  return file_ + ":" + (path_ == "/" ? "/" + child : path_ + "/" + child);
}

namespace {
void write_attr(const Node& node, const std::string& where, const std::string& name, hid_t ftype, hid_t mtype,
                hid_t space, const void* data) {
  const htri_t exists = H5Aexists(node.id(), name.c_str());
  if (exists > 0) check_status(H5Adelete(node.id(), name.c_str()), where, fmt::format("cannot replace attribute '{}'", name));
  Handle a(check_id(H5Acreate2(node.id(), name.c_str(), ftype, space, H5P_DEFAULT, H5P_DEFAULT), where,
                    fmt::format("cannot create attribute '{}'", name)),
           H5Aclose);
  check_status(H5Awrite(a.get(), mtype, data), where, fmt::format("cannot write attribute '{}'", name));
}

Handle scalar_space() { return Handle(H5Screate(H5S_SCALAR), H5Sclose); }
Handle vector_space(size_t n) {
  const hsize_t dims[1] = {n};
  return Handle(H5Screate_simple(1, dims, nullptr), H5Sclose);
}
}  // namespace

void Node::set_attr_i64(const std::string& name, int64_t value) {
  write_attr(*this, where(), name, H5T_STD_I64LE, H5T_NATIVE_INT64, scalar_space().get(), &value);
}
void Node::set_attr_f64(const std::string& name, double value) {
  write_attr(*this, where(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, scalar_space().get(), &value);
}
void Node::set_attr_string(const std::string& name, std::string_view value) {
  const std::string s(value);
  const char* p = s.c_str();
  Handle t = vlen_string_type();
  write_attr(*this, where(), name, t.get(), t.get(), scalar_space().get(), &p);
}
void Node::set_attr_i64_array(const std::string& name, std::span<const int64_t> values) {
  write_attr(*this, where(), name, H5T_STD_I64LE, H5T_NATIVE_INT64, vector_space(values.size()).get(), values.data());
}
void Node::set_attr_f64_array(const std::string& name, std::span<const double> values) {
  write_attr(*this, where(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, vector_space(values.size()).get(), values.data());
}

bool Node::has_attr(const std::string& name) const {
  const htri_t e = H5Aexists(id(), name.c_str());
  if (e < 0) fail(where(), fmt::format("cannot query attribute '{}'", name));
  return e > 0;
}

std::vector<std::string> Node::attr_names() const {
  std::vector<std::string> names;
  hsize_t idx = 0;
  const herr_t st = H5Aiterate2(
      id(), H5_INDEX_NAME, H5_ITER_INC, &idx,
      [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      },
      &names);
  check_status(st, where(), "cannot list attributes");
  return names;
}

namespace {
Handle open_attr(const Node& node, const std::string& where, const std::string& name) {
  const htri_t e = H5Aexists(node.id(), name.c_str());
  if (e <= 0) fail(where, fmt::format("has no attribute '{}'", name));
  return Handle(check_id(H5Aopen(node.id(), name.c_str(), H5P_DEFAULT), where, fmt::format("cannot open attribute '{}'", name)),
                H5Aclose);
}

template <typename T>
std::vector<T> read_numeric_attr(const Node& node, const std::string& where, const std::string& name) {
  Handle a = open_attr(node, where, name);
  Handle type(H5Aget_type(a.get()), H5Tclose);
  Handle space(H5Aget_space(a.get()), H5Sclose);
  const H5T_class_t want = std::is_integral_v<T> ? H5T_INTEGER : H5T_FLOAT;
  if (H5Tget_class(type.get()) != want) {
    fail(where, fmt::format("attribute '{}' has type {}, expected {}", name, h5_class_name(type.get()),
                            std::is_integral_v<T> ? "integer" : "float"));
  }
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<T> out(size_t(std::max<hssize_t>(n, 0)));
  if (!out.empty()) {
    check_status(H5Aread(a.get(), std::is_integral_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, out.data()), where,
                 fmt::format("cannot read attribute '{}'", name));
  }
  return out;
}

template <typename T>
T read_scalar_attr(const Node& node, const std::string& where, const std::string& name) {
  const auto v = read_numeric_attr<T>(node, where, name);
  if (v.size() != 1) throw_input_error("{}: attribute '{}' has {} values, expected a scalar", where, name, v.size());
  return v[0];
}
}  // namespace

AttrInfo Node::attr_info(const std::string& name) const {
  Handle a = open_attr(*this, where(), name);
  Handle type(H5Aget_type(a.get()), H5Tclose);
  Handle space(H5Aget_space(a.get()), H5Sclose);
  AttrInfo info;
  info.name = name;
  info.shape = space_shape(space.get());
  info.is_string = H5Tget_class(type.get()) == H5T_STRING;
  if (!info.is_string) {
    const auto t = dtype_from_h5(type.get());
    if (!t) fail(where(), fmt::format("attribute '{}' has unsupported type {}", name, h5_class_name(type.get())));
    info.dtype = *t;
  }
  return info;
}

int64_t Node::attr_i64(const std::string& name) const { return read_scalar_attr<int64_t>(*this, where(), name); }
double Node::attr_f64(const std::string& name) const { return read_scalar_attr<double>(*this, where(), name); }
std::vector<int64_t> Node::attr_i64_array(const std::string& name) const {
  return read_numeric_attr<int64_t>(*this, where(), name);
}
std::vector<double> Node::attr_f64_array(const std::string& name) const {
  return read_numeric_attr<double>(*this, where(), name);
}
std::string Node::attr_string(const std::string& name) const {
  Handle a = open_attr(*this, where(), name);
  auto v = read_string_values(a.get(), true, where() + " attribute '" + name + "'");
  if (v.size() != 1) throw_input_error("{}: attribute '{}' has {} strings, expected one", where(), name, v.size());
  return v[0];
}

// ---------------------------------------------------------------------------------------------
std::vector<int64_t> Dataset::shape() const {
  Handle space(check_id(H5Dget_space(id()), where(), "cannot read the shape"), H5Sclose);
  return space_shape(space.get());
}

bool Dataset::is_string() const {
  Handle type(check_id(H5Dget_type(id()), where(), "cannot read the type"), H5Tclose);
  return H5Tget_class(type.get()) == H5T_STRING;
}

DType Dataset::dtype() const {
  Handle type(check_id(H5Dget_type(id()), where(), "cannot read the type"), H5Tclose);
  const auto t = dtype_from_h5(type.get());
  if (!t) fail(where(), fmt::format("has unsupported element type {}", h5_class_name(type.get())));
  return *t;
}

namespace {
uint64_t checked_numel(std::span<const int64_t> shape, const std::string& where) {
  const auto n = shape_numel(shape);
  if (!n) throw_input_error("{}: shape {} has more elements than 64 bits count", where, shape_string(shape));
  return *n;
}
}  // namespace

uint64_t Dataset::numel() const { return checked_numel(shape(), where()); }

uint64_t Dataset::slab_numel() const {
  const auto s = shape();
  if (s.empty()) throw_input_error("{}: is a scalar, it has no first axis to index", where());
  return checked_numel(std::span<const int64_t>(s).subspan(1), where());
}

uint64_t Dataset::storage_bytes() const { return uint64_t(H5Dget_storage_size(id())); }

void Dataset::check_declared(uint64_t elements, DType type) const {
  const uint64_t size = dtype_size(type);
  const uint64_t stored = storage_bytes();
  // Deflate expands at most ~1032x; anything beyond that is space the file never stored
  // (unallocated chunks, a rewritten header) and is refused before memory is taken for it.
  const uint64_t bound = stored > (UINT64_MAX - kSlackBytes) / kMaxExpansion ? UINT64_MAX : stored * kMaxExpansion + kSlackBytes;
  if (elements > bound / size) {
    throw_input_error("{}: declares {} elements ({} bytes of {}) but the file stores {} bytes for it (unallocated or corrupt)",
                      where(), elements, elements > UINT64_MAX / size ? std::string("> 2^64") : std::to_string(elements * size),
                      dtype_name(type), stored);
  }
}

void Dataset::check_count(size_t got, uint64_t expected) const {
  HOST3R_CHECK_MSG(got == expected, "{}: writing {} values, the dataset (or slab) holds {}", where(), got, expected);
}

void Dataset::check_shape(std::span<const int64_t> expected) const {
  const auto s = shape();
  if (!std::equal(s.begin(), s.end(), expected.begin(), expected.end())) {
    throw_input_error("{}: has shape {}, expected {}", where(), shape_string(s), shape_string(expected));
  }
}

namespace {
// File and memory dataspaces for the whole dataset (index < 0) or one slab along axis 0.
std::pair<Handle, Handle> select_spaces(const Dataset& d, const std::string& where, int64_t index) {
  Handle fspace(check_id(H5Dget_space(d.id()), where, "cannot read the shape"), H5Sclose);
  if (index < 0) return {std::move(fspace), Handle()};
  const auto s = space_shape(fspace.get());
  if (s.empty()) throw_input_error("{}: is a scalar, it has no first axis to index", where);
  if (index >= s[0]) throw_input_error("{}: index {} is out of range, the first axis has {} entries", where, index, s[0]);
  std::vector<hsize_t> start(s.size(), 0), count(s.begin(), s.end());
  start[0] = hsize_t(index);
  count[0] = 1;
  check_status(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr), where,
               "cannot select a hyperslab");
  const hsize_t n = checked_numel(std::span<const int64_t>(s).subspan(1), where);
  const hsize_t mdims[1] = {n};
  Handle mspace(H5Screate_simple(1, mdims, nullptr), H5Sclose);
  return {std::move(fspace), std::move(mspace)};
}
}  // namespace

void Dataset::read_raw(DType type, void* out, int64_t index) const {
  const DType stored = dtype();
  if (stored != type) {
    throw_input_error("{}: has type {}, expected {}", where(), dtype_name(stored), dtype_name(type));
  }
  if ((index < 0 ? numel() : slab_numel()) == 0) return;
  auto [fspace, mspace] = select_spaces(*this, where(), index);
  const hid_t ms = index < 0 ? H5S_ALL : mspace.get();
  const hid_t fs_id = index < 0 ? H5S_ALL : fspace.get();
  check_status(H5Dread(id(), native_type(type), ms, fs_id, H5P_DEFAULT, out), where(),
               index < 0 ? std::string("cannot read") : fmt::format("cannot read entry {}", index));
}

void Dataset::write_raw(DType type, const void* data, int64_t index) {
  const DType stored = dtype();
  HOST3R_CHECK_MSG(stored == type, "{}: writing {} into a {} dataset", where(), dtype_name(type), dtype_name(stored));
  if ((index < 0 ? numel() : slab_numel()) == 0) return;
  auto [fspace, mspace] = select_spaces(*this, where(), index);
  const hid_t ms = index < 0 ? H5S_ALL : mspace.get();
  const hid_t fs_id = index < 0 ? H5S_ALL : fspace.get();
  check_status(H5Dwrite(id(), native_type(type), ms, fs_id, H5P_DEFAULT, data), where(),
               index < 0 ? std::string("cannot write") : fmt::format("cannot write entry {}", index));
}

void Dataset::resize_first(int64_t n) {
  auto s = shape();
  HOST3R_CHECK_MSG(!s.empty() && n >= 0, "{}: cannot resize", where());
  std::vector<hsize_t> dims(s.begin(), s.end());
  dims[0] = hsize_t(n);
  check_status(H5Dset_extent(id(), dims.data()), where(), "cannot resize (was it created extendable?)");
}

std::vector<std::string> Dataset::read_strings() const { return read_string_values(id(), false, where()); }

// ---------------------------------------------------------------------------------------------
std::string Group::child_path(const std::string& name) const { return path_ == "/" ? "/" + name : path_ + "/" + name; }

Group Group::create_group(const std::string& name) {
  Handle lcpl = link_create_props();
  Handle g(check_id(H5Gcreate2(id(), name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), where(name),
                    "cannot create group"),
           H5Gclose);
  return Group(std::move(g), file_, child_path(name));
}

Group Group::open_group(const std::string& name) const {
  if (!exists(name)) throw_input_error("{}: group does not exist", where(name));
  Handle g(check_id(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), where(name), "cannot open group (is it a dataset?)"),
           H5Gclose);
  return Group(std::move(g), file_, child_path(name));
}

Group Group::require_group(const std::string& name) { return exists(name) ? open_group(name) : create_group(name); }

bool Group::exists(const std::string& name) const {
  size_t pos = 0;
  while (true) {
    const size_t slash = name.find('/', pos);
    const std::string prefix = name.substr(0, slash);
    if (!prefix.empty()) {
      const htri_t e = H5Lexists(id(), prefix.c_str(), H5P_DEFAULT);
      if (e < 0) fail(where(prefix), "cannot query link");
      if (e == 0) return false;
    }
    if (slash == std::string::npos) return true;
    pos = slash + 1;
  }
}

std::vector<std::string> Group::children() const {
  std::vector<std::string> names;
  hsize_t idx = 0;
  const herr_t st = H5Literate(
      id(), H5_INDEX_NAME, H5_ITER_INC, &idx,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      },
      &names);
  check_status(st, where(), "cannot list children");
  return names;
}

ChildKind Group::child_kind(const std::string& name) const {
  if (!exists(name)) throw_input_error("{}: does not exist", where(name));
  Handle o(check_id(H5Oopen(id(), name.c_str(), H5P_DEFAULT), where(name), "cannot open object"), H5Oclose);
  switch (H5Iget_type(o.get())) {
    case H5I_GROUP: return ChildKind::kGroup;
    case H5I_DATASET: return ChildKind::kDataset;
    default: return ChildKind::kOther;
  }
}

Dataset Group::create_dataset(const std::string& name, DType type, const std::vector<int64_t>& shape,
                              const DatasetOptions& options) {
  HOST3R_CHECK_MSG(shape_numel(shape).has_value(), "{}: bad shape {}", where(name), shape_string(shape));
  HOST3R_CHECK_MSG(!options.extendable || !shape.empty(), "{}: a scalar cannot be extendable", where(name));
  const size_t rank = shape.size();
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  std::vector<hsize_t> maxdims = dims;
  if (options.extendable) maxdims[0] = H5S_UNLIMITED;
  Handle space(rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(int(rank), dims.data(), maxdims.data()), H5Sclose);
  check_id(space.get(), where(name), "cannot create dataspace");
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (rank > 0) {
    std::vector<hsize_t> chunk(rank);
    if (!options.chunk.empty()) {
      HOST3R_CHECK_MSG(options.chunk.size() == rank, "{}: chunk rank {} for a rank-{} dataset", where(name),
                       options.chunk.size(), rank);
      for (size_t i = 0; i < rank; ++i) chunk[i] = hsize_t(std::max<int64_t>(1, options.chunk[i]));
    } else {
      uint64_t row_bytes = dtype_size(type);
      for (size_t i = 1; i < rank; ++i) {
        chunk[i] = hsize_t(std::max<int64_t>(1, shape[i]));
        row_bytes *= chunk[i];
      }
      constexpr uint64_t kTargetChunkBytes = 1 << 20;
      const uint64_t rows = std::max<uint64_t>(1, kTargetChunkBytes / std::max<uint64_t>(1, row_bytes));
      chunk[0] = hsize_t(std::max<uint64_t>(1, std::min<uint64_t>(rows, options.extendable ? rows : uint64_t(std::max<int64_t>(1, shape[0])))));
    }
    check_status(H5Pset_chunk(dcpl.get(), int(rank), chunk.data()), where(name), "cannot set chunking");
    if (options.deflate_level > 0) {
      if (options.shuffle) H5Pset_shuffle(dcpl.get());
      check_status(H5Pset_deflate(dcpl.get(), unsigned(std::min(options.deflate_level, 9))), where(name),
                   "cannot enable deflate");
    }
  }
  Handle lcpl = link_create_props();
  Handle d(check_id(H5Dcreate2(id(), name.c_str(), file_type(type), space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
                    where(name), "cannot create dataset"),
           H5Dclose);
  return Dataset(std::move(d), file_, child_path(name));
}

Dataset Group::open_dataset(const std::string& name) const {
  if (!exists(name)) throw_input_error("{}: dataset does not exist", where(name));
  Handle d(check_id(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), where(name), "cannot open dataset (is it a group?)"),
           H5Dclose);
  return Dataset(std::move(d), file_, child_path(name));
}

void Group::write_string(const std::string& name, std::string_view value) {
  const std::string s(value);
  const char* p = s.c_str();
  Handle t = vlen_string_type();
  Handle space = scalar_space();
  Handle lcpl = link_create_props();
  Handle d(check_id(H5Dcreate2(id(), name.c_str(), t.get(), space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                    where(name), "cannot create string dataset"),
           H5Dclose);
  check_status(H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), where(name), "cannot write string");
}

void Group::write_strings(const std::string& name, const std::vector<std::string>& values) {
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  Handle t = vlen_string_type();
  Handle space = vector_space(values.size());
  Handle lcpl = link_create_props();
  Handle d(check_id(H5Dcreate2(id(), name.c_str(), t.get(), space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                    where(name), "cannot create string dataset"),
           H5Dclose);
  if (!values.empty()) {
    check_status(H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), where(name), "cannot write strings");
  }
}

std::string Group::read_string(const std::string& name) const {
  const auto v = open_dataset(name).read_strings();
  if (v.size() != 1) throw_input_error("{}: holds {} strings, expected one", where(name), v.size());
  return v[0];
}

std::vector<std::string> Group::read_strings(const std::string& name) const { return open_dataset(name).read_strings(); }

// ---------------------------------------------------------------------------------------------
File File::create(const fs::path& path) {
  init_library();
  ensure_directory(path.parent_path());
  File f;
  f.final_path_ = path;
  f.temp_path_ = temp_path_beside(path);
  f.file_ = path.string();
  f.path_ = "/";
  Handle fapl = file_access_props();
  const hid_t id = H5Fcreate(f.temp_path_.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get());
  if (id < 0) {
    f.temp_path_.clear();
    fail(path.string(), "cannot create HDF5 file");
  }
  f.handle_ = Handle(id, H5Fclose);
  f.uncaught_at_create_ = std::uncaught_exceptions();
  return f;
}

namespace {
// --- metadata probe in a child process -----------------------------------------------------
// libhdf5 1.10.8 (Debian 12) crashes (SIGSEGV in H5HG_read's memcpy) or loops forever on some
// corrupt global heaps, reached by reading a variable-length string (found by tests/fuzz). A
// file is therefore first walked in a forked child: every object's attributes read (strings
// included) and every string dataset up to kProbeMaxStrings values; a child that dies or does
// not finish within probe_seconds() (10 s) turns into an InputError naming the file, instead of taking
// the process down or hanging it. HDF5 errors in the child are ignored: the real open reports them.
// HOST3R_HDF5_PROBE_SECONDS (1..600) overrides the bound (tests/fuzz/run.sh uses 1).
// The child's memory is capped too (cap_child_memory): a variable-length string's length is a
// 32-bit field of the attribute's own bytes, and libhdf5 allocates what it says before it reads
// the heap, so a 45 KB shard took 4.3 GB and 13 s (tests/fuzz: shard target). A read the cap stops
// ends the probe with kProbeOutOfMemory, and the open refuses the file without the parent making
// the same allocation.
int probe_seconds() {
  static const int seconds = [] {
    const char* v = std::getenv("HOST3R_HDF5_PROBE_SECONDS");
    const int s = v ? std::atoi(v) : 10;
    return s >= 1 && s <= 600 ? s : 10;
  }();
  return seconds;
}
constexpr int kProbeMaxObjects = 200000;
constexpr hssize_t kProbeMaxStrings = 100000;

// Memory the probe child may allocate beyond what it inherited: a base for libhdf5's own state
// plus twice the file (no string a file holds is longer than the file).
constexpr uint64_t kProbeBaseBytes = uint64_t(256) << 20;
constexpr int kProbeOutOfMemory = 3;  // the child's exit status when a read hit the cap

uint64_t probe_memory_cap(uint64_t file_bytes) { return kProbeBaseBytes + 2 * file_bytes; }

// Caps the calling (child) process's address space at its present size plus extra bytes. Only
// async-signal-safe calls: the parent may have had other threads at the fork.
void cap_child_memory(uint64_t extra) {
  const int fd = ::open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  char buf[64] = {};
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return;
  uint64_t pages = 0;
  for (ssize_t i = 0; i < n && buf[i] >= '0' && buf[i] <= '9'; ++i) pages = pages * 10 + uint64_t(buf[i] - '0');
  const long page = ::sysconf(_SC_PAGESIZE);
  if (pages == 0 || page <= 0) return;
  rlimit r{};
  if (::getrlimit(RLIMIT_AS, &r) != 0) return;
  rlim_t want = rlim_t(pages) * rlim_t(page) + rlim_t(extra);
  if (r.rlim_max != RLIM_INFINITY && want > r.rlim_max) want = r.rlim_max;
  if (r.rlim_cur != RLIM_INFINITY && want > r.rlim_cur) return;  // a tighter limit is already set
  r.rlim_cur = want;
  ::setrlimit(RLIMIT_AS, &r);
}

struct ProbeState {
  int objects = 0;
};

// Reads an attribute's or a dataset's strings in the child; a read that fails for want of memory
// (malloc's ENOMEM under the cap) ends the child with kProbeOutOfMemory.
void probe_strings(hid_t obj, bool is_attr) {
  errno = 0;
  try {
    (void)read_string_values(obj, is_attr, "");
  } catch (...) {
    if (errno == ENOMEM) ::_exit(kProbeOutOfMemory);
  }
}

herr_t probe_attribute(hid_t location, const char* name, const H5A_info_t*, void*) {
  const hid_t a = H5Aopen(location, name, H5P_DEFAULT);
  if (a < 0) return 0;
  const hid_t t = H5Aget_type(a);
  if (t >= 0 && H5Tget_class(t) == H5T_STRING) probe_strings(a, true);
  if (t >= 0) H5Tclose(t);
  H5Aclose(a);
  return 0;
}

herr_t probe_object(hid_t file, const char* name, const H5O_info_t* info, void* data) {
  auto* state = static_cast<ProbeState*>(data);
  if (++state->objects > kProbeMaxObjects) return 1;  // enough: stop the walk
  const hid_t o = H5Oopen(file, name, H5P_DEFAULT);
  if (o < 0) return 0;
  hsize_t index = 0;
  // The root's attributes ("."): read through the file handle before the walk (probe_in_child).
  if (std::strcmp(name, ".") != 0) H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_NATIVE, &index, probe_attribute, nullptr);
  if (info->type == H5O_TYPE_DATASET) {
    const hid_t t = H5Dget_type(o), space = H5Dget_space(o);
    if (t >= 0 && space >= 0 && H5Tget_class(t) == H5T_STRING &&
        H5Sget_simple_extent_npoints(space) <= kProbeMaxStrings)
      probe_strings(o, false);
    if (t >= 0) H5Tclose(t);
    if (space >= 0) H5Sclose(space);
  }
  H5Oclose(o);
  return 0;
}

void probe_in_child(const fs::path& path, const std::string& name) {
  std::error_code ec;
  const uint64_t size = fs::file_size(path, ec);
  const uint64_t file_bytes = ec ? 0 : size;
  const uint64_t cap = probe_memory_cap(file_bytes);
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) return;  // no child to spare: open without the probe
  if (pid == 0) {
    cap_child_memory(cap);
#if HOST3R_SANITIZER_BUILD
    // The child's crash is the parent's answer, not a finding: no report-time hook of the
    // parent's (a fuzzer's artifact writer) runs in it.
    __sanitizer_set_death_callback(nullptr);
#endif
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file >= 0) {
      // The root's attributes through the file handle, as File reads them: a corrupt root object
      // header can make H5Oopen(".") fail (so the walk below skips them) while attribute reads
      // through the file go on into the global heap (found by tests/fuzz: shard target).
      hsize_t index = 0;
      H5Aiterate2(file, H5_INDEX_NAME, H5_ITER_NATIVE, &index, probe_attribute, nullptr);
      ProbeState state;
      H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_NATIVE, probe_object, &state, H5O_INFO_BASIC);
    }
    ::_exit(0);  // no destructors or atexit handlers of the parent's state
  }
  int status = 0;
  for (int waited_ms = 0;; waited_ms += 5) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return;
    if (waited_ms >= probe_seconds() * 1000) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      throw_input_error("{}: corrupt HDF5 metadata: the HDF5 library did not finish reading it within {} s", name,
                        probe_seconds());
    }
    ::usleep(5000);
  }
  if (WIFSIGNALED(status))
    throw_input_error("{}: corrupt HDF5 metadata: the HDF5 library crashed reading it (signal {})", name,
                      WTERMSIG(status));
  if (WIFEXITED(status) && WEXITSTATUS(status) == kProbeOutOfMemory)
    throw_input_error("{}: corrupt HDF5 metadata: reading its strings needs more than {} MB (the file has {} bytes)",
                      name, cap >> 20, file_bytes);
  // The child exits 0 whatever HDF5 reported; another status is a sanitizer's report of a crash.
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
    throw_input_error("{}: corrupt HDF5 metadata: the HDF5 library crashed reading it (exit {})", name,
                      WEXITSTATUS(status));
}
}  // namespace

File File::open(const fs::path& path) {
  init_library();
  const std::string name = path.string();
  if (!fs::exists(path)) throw_input_error("{}: HDF5 file does not exist", name);
  const htri_t is_h5 = H5Fis_hdf5(path.c_str());
  if (is_h5 == 0) {
    H5Eclear2(H5E_DEFAULT);
    throw_input_error("{}: not an HDF5 file (no HDF5 signature found)", name);
  }
  if (is_h5 < 0) fail(name, "cannot read HDF5 file");
  probe_in_child(path, name);
  Handle fapl = file_access_props();
  File f;
  f.final_path_ = path;
  f.file_ = name;
  f.path_ = "/";
  f.handle_ = Handle(check_id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()), name,
                              "cannot open HDF5 file (truncated or corrupt?)"),
                     H5Fclose);
  return f;
}

File::File(File&& other) noexcept
    : Group(std::move(other)),
      final_path_(std::move(other.final_path_)),
      temp_path_(std::exchange(other.temp_path_, fs::path())),
      uncaught_at_create_(other.uncaught_at_create_) {}

File& File::operator=(File&& other) noexcept {
  if (this != &other) {
    this->~File();
    new (this) File(std::move(other));
  }
  return *this;
}

void File::close() {
  if (handle_.valid()) {
    const hid_t id = handle_.release();
    if (H5Fclose(id) < 0) {
      const std::string tmp = temp_path_.string();
      if (!temp_path_.empty()) {
        std::error_code ec;
        fs::remove(temp_path_, ec);
        temp_path_.clear();
      }
      fail(file_, "cannot close HDF5 file");
    }
  }
  if (!temp_path_.empty()) {
    std::error_code ec;
    fs::rename(temp_path_, final_path_, ec);
    if (ec) {
      fs::remove(temp_path_, ec);
      temp_path_.clear();
      throw_input_error("{}: cannot move the written HDF5 file into place ({})", file_, ec.message());
    }
    temp_path_.clear();
  }
}

void File::abandon() {
  handle_.reset();
  if (!temp_path_.empty()) {
    std::error_code ec;
    fs::remove(temp_path_, ec);
    temp_path_.clear();
  }
}

File::~File() {
  if (std::uncaught_exceptions() > uncaught_at_create_) {
    abandon();
    return;
  }
  try {
    close();
  } catch (const std::exception& e) {
    HOST3R_LOG_ERROR("{}", e.what());
  }
}

}  // namespace host3r::core::h5
