// Fuzz target: the YAML config loader (core/io/config.h) on a struct with every kind of field
// it binds: scalars, strings, vectors, arrays, pairs, optionals, maps, enums, nested structs and
// lists of them, with a check().
#include "core/io/config.h"
#include "tests/fuzz/fuzz_common.h"

namespace {
enum class Kind { kA, kB };
constexpr std::pair<Kind, std::string_view> kKindNames[] = {{Kind::kA, "a"}, {Kind::kB, "b"}};
std::span<const std::pair<Kind, std::string_view>> config_enum_table(Kind) { return kKindNames; }

struct Inner {
  double x = 1.0;
  std::array<int, 2> size = {4, 3};
  template <typename V>
  void visit(V& v) {
    v("x", x);
    v("size", size);
  }
  void check() const {
    if (!(x > 0)) host3r::core::throw_input_error("x must be > 0, got {}", x);
  }
};
struct Outer {
  std::string name = "n";
  int count = 1;
  uint32_t seed = 0;
  bool flag = false;
  float scale = 1.f;
  std::vector<double> values;
  std::pair<int, int> range = {0, 1};
  std::optional<double> focal;
  Kind kind = Kind::kA;
  Inner inner;
  std::vector<Inner> list;
  std::map<std::string, int> weights;
  std::vector<std::array<int, 2>> sizes;
  template <typename V>
  void visit(V& v) {
    v("name", name);
    v("count", count);
    v("seed", seed);
    v("flag", flag);
    v("scale", scale);
    v("values", values);
    v("range", range);
    v("focal", focal);
    v("kind", kind);
    v("inner", inner);
    v("list", list);
    v("weights", weights);
    v("sizes", sizes);
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  host3r::fuzz::run_reader([&] {
    (void)host3r::core::parse_config<Outer>(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
  });
  return 0;
}
