#pragma once
// RAII wrapper over the HDF5 1.10 C API: files, groups, chunked + deflate-compressed
// datasets of any rank, hyperslab access along the first axis, attributes, string datasets.
//
//  - File::create(path) writes to a temp file beside `path`; close() (or the destructor when no
//    exception is unwinding) closes it and renames it over `path`. If the File is destroyed
//    during stack unwinding, the temp file is deleted and `path` is untouched.
//  - File::open(path) opens read-only.
//  - Element types: u8, i32, i64, f32, f64 (also i8/u16/i16/u32/u64 on read). Typed reads
//    require the stored type to match exactly: "<file>:/grp/depth has type f64, expected f32".
//  - HDF5's automatic error printing to stderr is switched off; every failure becomes a
//    core::InputError naming the file and the object path, with HDF5's innermost message.
//    Truncated or non-HDF5 files give a clean InputError on open.
//  - Objects hold their own handles; Group/Dataset objects may outlive the File variable that
//    made them only until that File is closed (the file is closed with H5F_CLOSE_STRONG).
//  - HDF5 (Debian's serial build) is not thread-safe: use it from one thread at a time.
// Names passed to Group methods may be relative paths ("a/b/c").
#include <hdf5.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/io/dtype.h"
#include "core/util/fs.h"

namespace host3r::core::h5 {

// An owned hid_t with its close function; movable.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();
  hid_t release() { const hid_t id = id_; id_ = H5I_INVALID_HID; return id; }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

struct DatasetOptions {
  std::vector<int64_t> chunk;  // empty: whole trailing dims, ~1 MiB along the first axis
  int deflate_level = 4;       // 0 = no compression
  bool shuffle = true;         // byte shuffle before deflate (helps floats)
  bool extendable = false;     // first axis unlimited (grow with Dataset::append)
};

enum class ChildKind { kGroup, kDataset, kOther };

struct AttrInfo {
  std::string name;
  bool is_string = false;
  DType dtype = DType::kF64;   // when !is_string
  std::vector<int64_t> shape;  // {} for a scalar
};

// Something that carries attributes (a group or a dataset).
class Node {
 public:
  const std::string& file_name() const { return file_; }
  const std::string& object_path() const { return path_; }
  hid_t id() const { return handle_.get(); }

  template <typename T>
  void set_attr(const std::string& name, const T& value) {
    if constexpr (std::is_same_v<T, bool> || std::is_integral_v<T>) {
      set_attr_i64(name, static_cast<int64_t>(value));
    } else if constexpr (std::is_floating_point_v<T>) {
      set_attr_f64(name, static_cast<double>(value));
    } else if constexpr (std::is_convertible_v<const T&, std::string_view>) {
      set_attr_string(name, std::string_view(value));
    } else {
      using E = typename T::value_type;
      static_assert(std::is_arithmetic_v<E>, "attribute arrays hold numbers");
      if constexpr (std::is_integral_v<E>) {
        std::vector<int64_t> v(value.begin(), value.end());
        set_attr_i64_array(name, v);
      } else {
        std::vector<double> v(value.begin(), value.end());
        set_attr_f64_array(name, v);
      }
    }
  }
  void set_attr_i64(const std::string& name, int64_t value);
  void set_attr_f64(const std::string& name, double value);
  void set_attr_string(const std::string& name, std::string_view value);
  void set_attr_i64_array(const std::string& name, std::span<const int64_t> values);
  void set_attr_f64_array(const std::string& name, std::span<const double> values);

  bool has_attr(const std::string& name) const;
  std::vector<std::string> attr_names() const;
  AttrInfo attr_info(const std::string& name) const;
  // Integer attributes of any width read as i64, float ones as f64; scalars also read as
  // 1-element arrays. A missing attribute or other class -> InputError naming it.
  int64_t attr_i64(const std::string& name) const;
  double attr_f64(const std::string& name) const;
  std::string attr_string(const std::string& name) const;
  std::vector<int64_t> attr_i64_array(const std::string& name) const;
  std::vector<double> attr_f64_array(const std::string& name) const;

 protected:
  Node() = default;
  Node(Handle h, std::string file, std::string path) : handle_(std::move(h)), file_(std::move(file)), path_(std::move(path)) {}
  std::string where(const std::string& child = {}) const;  // "<file>:/grp/child"
  Handle handle_;
  std::string file_;
  std::string path_;
};

class Dataset : public Node {
 public:
  Dataset() = default;
  std::vector<int64_t> shape() const;
  int rank() const { return int(shape().size()); }
  bool is_string() const;
  // Numeric element type; InputError for strings/compounds/enums.
  DType dtype() const;

  template <typename T>
  std::vector<T> read() const {
    check_declared(numel(), dtype_of<T>());
    std::vector<T> out(numel());
    read_raw(dtype_of<T>(), out.data(), -1);
    return out;
  }
  // Element `index` along the first axis: prod(shape[1:]) values.
  template <typename T>
  std::vector<T> read_slab(int64_t index) const {
    check_declared(slab_numel(), dtype_of<T>());
    std::vector<T> out(slab_numel());
    read_raw(dtype_of<T>(), out.data(), index);
    return out;
  }
  template <typename T>
  void write(std::span<const T> values) {
    check_count(values.size(), numel());
    write_raw(dtype_of<T>(), values.data(), -1);
  }
  template <typename T>
  void write_slab(int64_t index, std::span<const T> values) {
    check_count(values.size(), slab_numel());
    write_raw(dtype_of<T>(), values.data(), index);
  }
  // Extendable datasets: grow the first axis by one and write that slab. Returns its index.
  template <typename T>
  int64_t append(std::span<const T> values) {
    const int64_t index = shape()[0];
    resize_first(index + 1);
    write_slab(index, values);
    return index;
  }
  void resize_first(int64_t n);
  // InputError "<file>:/x has shape [2,3], expected [3,3]" on mismatch.
  void check_shape(std::span<const int64_t> expected) const;
  std::vector<std::string> read_strings() const;  // any string dataset, fixed or variable length
  // Element counts; InputError naming the dataset when the shape's product overflows 64 bits.
  uint64_t numel() const;
  uint64_t slab_numel() const;
  // Bytes the file holds for the dataset (compressed, allocated chunks only).
  uint64_t storage_bytes() const;
  // InputError unless `elements` of `type` could come from storage_bytes(): at most
  // kMaxExpansion times the stored bytes plus kSlackBytes (fill-value datasets of a few KB).
  // read() and read_slab() check before they allocate.
  static constexpr uint64_t kMaxExpansion = 1100;
  static constexpr uint64_t kSlackBytes = uint64_t(1) << 20;
  void check_declared(uint64_t elements, DType type) const;
  // Raw element access (type checked against the stored type); index -1 = whole dataset.
  void read_raw(DType type, void* out, int64_t index) const;
  void write_raw(DType type, const void* data, int64_t index);

 private:
  friend class Group;
  Dataset(Handle h, std::string file, std::string path) : Node(std::move(h), std::move(file), std::move(path)) {}
  void check_count(size_t got, uint64_t expected) const;
};

class Group : public Node {
 public:
  Group() = default;
  Group create_group(const std::string& name);
  Group open_group(const std::string& name) const;
  Group require_group(const std::string& name);  // open or create
  bool exists(const std::string& name) const;    // every component of a relative path checked
  std::vector<std::string> children() const;     // names in creation/name order
  ChildKind child_kind(const std::string& name) const;

  Dataset create_dataset(const std::string& name, DType type, const std::vector<int64_t>& shape,
                         const DatasetOptions& options = {});
  Dataset open_dataset(const std::string& name) const;
  template <typename T>
  Dataset write(const std::string& name, std::span<const T> values, const std::vector<int64_t>& shape,
                const DatasetOptions& options = {}) {
    Dataset d = create_dataset(name, dtype_of<T>(), shape, options);
    d.write(values);
    return d;
  }
  template <typename T>
  std::vector<T> read(const std::string& name) const {
    return open_dataset(name).read<T>();
  }
  // Reads and checks the shape: "<file>:/x has shape [2,3], expected [3,3]".
  template <typename T>
  std::vector<T> read(const std::string& name, std::span<const int64_t> expected_shape) const {
    Dataset d = open_dataset(name);
    d.check_shape(expected_shape);
    return d.read<T>();
  }
  void write_string(const std::string& name, std::string_view value);
  void write_strings(const std::string& name, const std::vector<std::string>& values);
  std::string read_string(const std::string& name) const;
  std::vector<std::string> read_strings(const std::string& name) const;

 protected:
  friend class File;
  Group(Handle h, std::string file, std::string path) : Node(std::move(h), std::move(file), std::move(path)) {}
  std::string child_path(const std::string& name) const;
};

class File : public Group {
 public:
  static File create(const fs::path& path);
  static File open(const fs::path& path);
  File() = default;
  File(File&& other) noexcept;
  File& operator=(File&& other) noexcept;
  ~File();
  // Flushes and closes; for a created file, moves it into place. Idempotent.
  void close();
  // Closes and deletes the temp file of a created file without publishing it.
  void abandon();
  const fs::path& path() const { return final_path_; }

 private:
  fs::path final_path_;
  fs::path temp_path_;  // empty for read-only files
  int uncaught_at_create_ = 0;
};

}  // namespace host3r::core::h5
