#pragma once
// YAML configs mapped onto option structs.
//
// An options struct has inline defaults, a visit() that names every field once, and
// optionally a check() that throws core::InputError for invalid values:
//
//   struct CameraOptions {
//     double fov_deg = 60.0;
//     std::array<int, 2> size = {512, 384};
//     template <typename V> void visit(V& v) {
//       v("fov_deg", fov_deg, "horizontal field of view, degrees");
//       v("size", size, "width, height in pixels");
//     }
//     void check() const { if (!(fov_deg > 0 && fov_deg < 180)) throw_input_error("fov_deg must be in (0, 180), got {}", fov_deg); }
//   };
//
// The same visit() drives loading (load_config / parse_config / apply_config_overrides) and
// writing the resolved options back out (config_to_yaml / save_config), so every run can save
// the options it ran with. Supported field types: bool, integers (range checked), float and
// double, std::string, enums with a table (below), std::vector<T>, std::array<T, N>,
// std::pair<A, B> (a 2-element sequence), std::optional<T> (null = empty),
// std::map<std::string, T>, and nested option structs (a mapping), in any combination.
//
// Rules: keys absent from the YAML keep their defaults; an unknown key is an InputError naming
// the key path, the file and line, and the known keys; a value of the wrong kind names the
// expected and the found value ("expected an integer, got 'abc'"); duplicate keys are errors;
// check() of every nested struct runs after it is loaded (its message is prefixed with the
// file and key path).
//
// Enums: declare, in the enum's namespace, a function found by ADL
//   std::span<const std::pair<Method, std::string_view>> config_enum_table(Method);
// listing every value with its YAML name.
#include <yaml-cpp/yaml.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::core {

namespace config_detail {

template <typename T>
struct IsVector : std::false_type {};
template <typename T, typename A>
struct IsVector<std::vector<T, A>> : std::true_type {};
template <typename T>
struct IsArray : std::false_type {};
template <typename T, size_t N>
struct IsArray<std::array<T, N>> : std::true_type {};
template <typename T>
struct IsPair : std::false_type {};
template <typename A, typename B>
struct IsPair<std::pair<A, B>> : std::true_type {};
template <typename T>
struct IsOptional : std::false_type {};
template <typename T>
struct IsOptional<std::optional<T>> : std::true_type {};
template <typename T>
struct IsStringMap : std::false_type {};
template <typename T, typename C, typename A>
struct IsStringMap<std::map<std::string, T, C, A>> : std::true_type {};

struct NullVisitor {
  template <typename T>
  void operator()(const char*, T&, const char* = nullptr) {}
};
template <typename T>
concept OptionsStruct = requires(T& t, NullVisitor& v) { t.visit(v); };
template <typename T>
concept HasCheck = requires(const T& t) { t.check(); };
template <typename E>
concept TabledEnum = std::is_enum_v<E> && requires(E e) { config_enum_table(e); };

// Where a value came from, for messages: "file.yaml:12: key 'camera.fov_deg'".
struct Source {
  std::string name;
  bool show_lines = true;  // false for text we made up (command-line overrides)
};
struct Where {
  const Source* source;
  std::string key;
  int line;  // 1-based, 0 = unknown
  std::string str() const {
    std::string s = source->name;
    if (line > 0 && source->show_lines) s += ":" + std::to_string(line);
    return key.empty() ? s : s + ": key '" + key + "'";
  }
};

inline int line_of(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

inline std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "null";
    case YAML::NodeType::Sequence: return "a sequence";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Scalar: return "'" + n.Scalar() + "'";
    default: return "nothing";
  }
}

[[noreturn]] inline void type_error(const Where& w, std::string_view expected, const YAML::Node& n) {
  throw_input_error("{}: expected {}, got {}", w.str(), expected, describe(n));
}

inline std::string join_child(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

template <typename T>
void decode(const YAML::Node& n, T& value, const Where& w);

template <OptionsStruct T>
void decode_struct(const YAML::Node& n, T& value, const Where& w);

// Visitor that reads fields of one mapping and remembers which keys it knew.
class Reader {
 public:
  Reader(const YAML::Node& map, const Where& w) : map_(map), where_(w) {}
  template <typename T>
  void operator()(const char* key, T& value, const char* /*doc*/ = nullptr) {
    known_.emplace_back(key);
    const YAML::Node child = map_[key];
    if (!child.IsDefined()) return;
    const Where w{where_.source, join_child(where_.key, key), line_of(child)};
    decode(child, value, w);
  }
  void finish() const {
    std::set<std::string> seen;
    for (auto it = map_.begin(); it != map_.end(); ++it) {
      const std::string key = it->first.Scalar();
      const Where w{where_.source, join_child(where_.key, key), line_of(it->first)};
      if (!seen.insert(key).second) throw_input_error("{}: duplicate key", w.str());
      bool found = false;
      for (const auto& k : known_) found = found || k == key;
      if (!found) {
        std::string list;
        for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
        throw_input_error("{}: unknown key (known keys{}: {})", w.str(),
                          where_.key.empty() ? "" : " of '" + where_.key + "'", list);
      }
    }
  }

 private:
  const YAML::Node& map_;
  Where where_;
  std::vector<std::string> known_;
};

template <OptionsStruct T>
void decode_struct(const YAML::Node& n, T& value, const Where& w) {
  if (n.IsNull()) return;  // "camera:" with nothing under it keeps the defaults
  if (!n.IsMap()) type_error(w, "a mapping", n);
  Reader reader(n, w);
  value.visit(reader);
  reader.finish();
  if constexpr (HasCheck<T>) {
    try {
      value.check();
    } catch (const InputError& e) {
      throw InputError(w.str() + ": " + e.what());
    }
  }
}

template <typename T>
T parse_integer(const YAML::Node& n, const Where& w) {
  const std::string& s = n.Scalar();
  std::string_view digits = s;
  if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
  T v{};
  const auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  if (ec == std::errc::result_out_of_range) {
    throw_input_error("{}: value {} is out of range [{}, {}]", w.str(), s, std::numeric_limits<T>::min(),
                      std::numeric_limits<T>::max());
  }
  if (ec != std::errc() || p != digits.data() + digits.size() || digits.empty()) {
    type_error(w, std::is_unsigned_v<T> ? "a non-negative integer" : "an integer", n);
  }
  return v;
}

inline double parse_double(const YAML::Node& n, const Where& w) {
  std::string s = n.Scalar();
  if (s == ".inf" || s == ".Inf" || s == "+.inf") return std::numeric_limits<double>::infinity();
  if (s == "-.inf" || s == "-.Inf") return -std::numeric_limits<double>::infinity();
  if (s == ".nan" || s == ".NaN") return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || std::isspace(static_cast<unsigned char>(s[0]))) type_error(w, "a number", n);
  return v;
}

template <typename T>
void decode(const YAML::Node& n, T& value, const Where& w) {
  using config_detail::describe;
  if constexpr (OptionsStruct<T>) {
    decode_struct(n, value, w);
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!n.IsScalar()) type_error(w, "true or false", n);
    const std::string& s = n.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") value = true;
    else if (s == "false" || s == "False" || s == "FALSE") value = false;
    else type_error(w, "true or false", n);
  } else if constexpr (std::is_integral_v<T>) {
    if (!n.IsScalar()) type_error(w, "an integer", n);
    value = parse_integer<T>(n, w);
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!n.IsScalar()) type_error(w, "a number", n);
    value = static_cast<T>(parse_double(n, w));
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!n.IsScalar()) type_error(w, "a string", n);
    value = n.Scalar();
  } else if constexpr (TabledEnum<T>) {
    if (!n.IsScalar()) type_error(w, "a name", n);
    std::string names;
    for (const auto& [e, name] : config_enum_table(T{})) {
      if (name == n.Scalar()) {
        value = e;
        return;
      }
      names += (names.empty() ? "" : ", ") + std::string(name);
    }
    type_error(w, "one of " + names, n);
  } else if constexpr (IsOptional<T>::value) {
    if (n.IsNull()) {
      value.reset();
    } else {
      typename T::value_type inner{};
      if (value) inner = *value;
      decode(n, inner, w);
      value = std::move(inner);
    }
  } else if constexpr (IsVector<T>::value) {
    if (!n.IsSequence()) type_error(w, "a sequence", n);
    T out(n.size());
    for (size_t i = 0; i < n.size(); ++i) {
      decode(n[i], out[i], Where{w.source, w.key + "[" + std::to_string(i) + "]", line_of(n[i])});
    }
    value = std::move(out);
  } else if constexpr (IsArray<T>::value) {
    if (!n.IsSequence()) type_error(w, "a sequence of " + std::to_string(value.size()) + " values", n);
    if (n.size() != value.size()) throw_input_error("{}: expected {} values, got {}", w.str(), value.size(), n.size());
    for (size_t i = 0; i < value.size(); ++i) {
      decode(n[i], value[i], Where{w.source, w.key + "[" + std::to_string(i) + "]", line_of(n[i])});
    }
  } else if constexpr (IsPair<T>::value) {
    if (!n.IsSequence()) type_error(w, "a sequence of 2 values", n);
    if (n.size() != 2) throw_input_error("{}: expected 2 values, got {}", w.str(), n.size());
    decode(n[0], value.first, Where{w.source, w.key + "[0]", line_of(n[0])});
    decode(n[1], value.second, Where{w.source, w.key + "[1]", line_of(n[1])});
  } else if constexpr (IsStringMap<T>::value) {
    if (n.IsNull()) {
      value.clear();
      return;
    }
    if (!n.IsMap()) type_error(w, "a mapping", n);
    T out;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string key = it->first.Scalar();
      const Where cw{w.source, join_child(w.key, key), line_of(it->first)};
      if (out.count(key)) throw_input_error("{}: duplicate key", cw.str());
      decode(it->second, out[key], cw);
    }
    value = std::move(out);
  } else {
    static_assert(sizeof(T) == 0, "unsupported config field type");
  }
}

// Visitor that emits the fields of one options struct.
class Writer {
 public:
  explicit Writer(YAML::Emitter& out) : out_(out) {}
  template <typename T>
  void operator()(const char* key, const T& value, const char* doc = nullptr) {
    out_ << YAML::Key << key << YAML::Value;
    emit(value);
    if (doc != nullptr && is_scalar<T>()) out_ << YAML::Comment(doc);
  }
  template <typename T>
  static constexpr bool is_scalar() {
    return std::is_arithmetic_v<T> || std::is_same_v<T, std::string> || TabledEnum<T>;
  }
  template <typename T>
  void emit(const T& value) {
    if constexpr (OptionsStruct<T>) {
      out_ << YAML::BeginMap;
      const_cast<T&>(value).visit(*this);  // visit only reads through a Writer
      out_ << YAML::EndMap;
    } else if constexpr (std::is_same_v<T, bool>) {
      out_ << (value ? "true" : "false");
    } else if constexpr (std::is_integral_v<T>) {
      out_ << std::to_string(value);
    } else if constexpr (std::is_floating_point_v<T>) {
      // Shortest text that reads back to the same value.
      out_ << fmt::format("{}", value);
    } else if constexpr (std::is_same_v<T, std::string>) {
      out_ << YAML::DoubleQuoted << value;
    } else if constexpr (TabledEnum<T>) {
      for (const auto& [e, name] : config_enum_table(T{})) {
        if (e == value) {
          out_ << std::string(name);
          return;
        }
      }
      HOST3R_CHECK_MSG(false, "enum value {} missing from its config table", static_cast<int64_t>(value));
    } else if constexpr (IsOptional<T>::value) {
      if (value) emit(*value);
      else out_ << YAML::Null;
    } else if constexpr (IsVector<T>::value || IsArray<T>::value) {
      using E = typename T::value_type;
      if constexpr (is_scalar<E>()) out_ << YAML::Flow;
      out_ << YAML::BeginSeq;
      for (const auto& e : value) emit(e);
      out_ << YAML::EndSeq;
    } else if constexpr (IsPair<T>::value) {
      out_ << YAML::Flow << YAML::BeginSeq;
      emit(value.first);
      emit(value.second);
      out_ << YAML::EndSeq;
    } else if constexpr (IsStringMap<T>::value) {
      out_ << YAML::BeginMap;
      for (const auto& [k, v] : value) {
        out_ << YAML::Key << k << YAML::Value;
        emit(v);
      }
      out_ << YAML::EndMap;
    } else {
      static_assert(sizeof(T) == 0, "unsupported config field type");
    }
  }

 private:
  YAML::Emitter& out_;
};

YAML::Node load_yaml_text(std::string_view text, const std::string& source);
YAML::Node load_yaml_file(const fs::path& path);

}  // namespace config_detail

namespace config_detail {
template <OptionsStruct T>
void parse_into(std::string_view yaml, const Source& source, T& options) {
  const YAML::Node root = load_yaml_text(yaml, source.name);
  if (!root.IsNull() && !root.IsMap()) {
    throw_input_error("{}: expected a mapping of options at the top level, got {}", source.name, describe(root));
  }
  decode_struct(root, options, Where{&source, "", 0});
}
}  // namespace config_detail

// Reads YAML text into `options` (fields not mentioned keep their current values).
template <config_detail::OptionsStruct T>
void parse_config_into(std::string_view yaml, const std::string& source, T& options) {
  config_detail::parse_into(yaml, config_detail::Source{source, true}, options);
}

template <config_detail::OptionsStruct T>
T parse_config(std::string_view yaml, const std::string& source) {
  T options{};
  parse_config_into(yaml, source, options);
  return options;
}

template <config_detail::OptionsStruct T>
void load_config_into(const fs::path& path, T& options) {
  if (!fs::exists(path)) throw_input_error("{}: config file does not exist", path.string());
  parse_config_into(read_file_text(path), path.string(), options);
}

template <config_detail::OptionsStruct T>
T load_config(const fs::path& path) {
  T options{};
  load_config_into(path, options);
  return options;
}

// Overrides such as "camera.fov_deg=45" or "sizes=[1, 2]" (the value is YAML), applied in
// order with the same checks as a file; source names them in messages (e.g. "--set").
template <config_detail::OptionsStruct T>
void apply_config_overrides(T& options, std::span<const std::string> overrides, const std::string& source = "--set") {
  for (const auto& o : overrides) {
    const size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0) throw_input_error("{}: override '{}' is not of the form key.path=value", source, o);
    const std::string path = o.substr(0, eq);
    std::string yaml;
    std::string indent;
    size_t start = 0;
    while (true) {
      const size_t dot = path.find('.', start);
      const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
      if (part.empty()) throw_input_error("{}: override '{}' has an empty key", source, o);
      yaml += indent + "\"" + part + "\":";
      if (dot == std::string::npos) break;
      yaml += "\n";
      indent += "  ";
      start = dot + 1;
    }
    yaml += " " + o.substr(eq + 1) + "\n";
    config_detail::parse_into(yaml, config_detail::Source{source + " '" + o + "'", false}, options);
  }
}

template <config_detail::OptionsStruct T>
std::string config_to_yaml(const T& options) {
  YAML::Emitter out;
  config_detail::Writer writer(out);
  writer.emit(options);
  return std::string(out.c_str()) + "\n";
}

template <config_detail::OptionsStruct T>
void save_config(const fs::path& path, const T& options) {
  write_file_atomic(path, std::string_view(config_to_yaml(options)));
}

}  // namespace host3r::core
