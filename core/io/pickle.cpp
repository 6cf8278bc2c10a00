#include "core/io/pickle.h"

#include <algorithm>
#include <cstring>
#include <set>
#include <functional>
#include <map>
#include <unordered_map>
#include <unordered_set>

#include "core/util/check.h"

namespace host3r::core {

const std::vector<std::string_view> kAllowedGlobals = {
    "collections.OrderedDict",
    "_codecs.encode",
    "argparse.Namespace",
    "torch._utils._rebuild_tensor_v2",
    "torch._utils._rebuild_parameter",
    "torch._utils._rebuild_parameter_with_state",
    "torch.FloatStorage",
    "torch.DoubleStorage",
    "torch.HalfStorage",
    "torch.BFloat16Storage",
    "torch.LongStorage",
    "torch.IntStorage",
    "torch.ShortStorage",
    "torch.CharStorage",
    "torch.ByteStorage",
    "torch.BoolStorage",
    "torch.Size",
    "numpy.ndarray",
    "numpy.dtype",
    "numpy.core.multiarray._reconstruct",
    "numpy.core.multiarray.scalar",
    "numpy.core.numeric._frombuffer",
    "numpy._core.multiarray._reconstruct",
    "numpy._core.multiarray.scalar",
    "numpy._core.numeric._frombuffer",
};

namespace {

using Kind = PickleNode::Kind;

PickleRef make(Kind k) {
  auto n = std::make_shared<PickleNode>();
  n->kind = k;
  return n;
}

class Unpickler {
 public:
  Unpickler(std::span<const uint8_t> bytes, const std::string& source) : b_(bytes), src_(source) {}

  PickleRef run() {
    while (true) {
      if (p_ >= b_.size()) fail("truncated pickle: no STOP opcode");
      op_pos_ = p_;
      const uint8_t op = b_[p_++];
      if (op == '.') {
        if (stack_.empty()) fail("STOP with an empty stack");
        return stack_.back();
      }
      step(op);
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw_input_error("{}: bad pickle at byte {}: {}", src_, op_pos_, what);
  }
  void need(uint64_t n) const {
    if (n > b_.size() - p_) fail(fmt::format("truncated pickle (needs {} more bytes, {} left)", n, b_.size() - p_));
  }
  uint64_t le(int n) {
    need(uint64_t(n));
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | b_[p_ + size_t(i)];
    p_ += size_t(n);
    return v;
  }
  std::string take(uint64_t n) {
    need(n);
    std::string s(reinterpret_cast<const char*>(b_.data() + p_), size_t(n));
    p_ += size_t(n);
    return s;
  }
  std::string line() {
    const auto* start = b_.data() + p_;
    const auto* nl = static_cast<const uint8_t*>(std::memchr(start, '\n', b_.size() - p_));
    if (nl == nullptr) fail("truncated pickle (unterminated text argument)");
    std::string s(reinterpret_cast<const char*>(start), size_t(nl - start));
    p_ += s.size() + 1;
    return s;
  }
  // A node built by the opcode gets its depth from its children (O(children)); in-place
  // additions go through adopt(). Nodes already parsed (memo gets, DUP) are pushed as they are:
  // settling them again would cost O(children) per reference.
  void push(PickleRef r) {
    settle(*r);
    stack_.push_back(std::move(r));
  }
  void push_existing(PickleRef r) { stack_.push_back(std::move(r)); }
  template <typename F>
  static void for_children(const PickleNode& n, F&& f) {
    for (const auto& c : n.items)
      if (c) f(*c);
    for (const auto& [k, v] : n.entries) {
      if (k) f(*k);
      if (v) f(*v);
    }
    if (n.state) f(*n.state);
  }
  void check_depth(const PickleNode& n) const {
    if (n.depth > kMaxPickleDepth) fail(fmt::format("containers nested deeper than {} levels", kMaxPickleDepth));
  }
  void settle(PickleNode& n) const {
    int d = 0;
    for_children(n, [&](const PickleNode& c) {
      if (&c == &n) fail(fmt::format("a {} that contains itself", n.kind_name()));
      d = std::max(d, c.depth + 1);
    });
    n.depth = d;
    check_depth(n);
  }
  // `child` added to the existing container `parent`: no cycle (parent must not be reachable
  // from child; the walk visits the child's subtree once), depth updated.
  void adopt(PickleNode& parent, const PickleRef& child) const {
    if (!child) return;
    if (child.get() == &parent) fail(fmt::format("a {} that contains itself", parent.kind_name()));
    if (child->depth > 0) {
      std::vector<const PickleNode*> todo{child.get()};
      std::unordered_set<const PickleNode*> seen{child.get()};
      while (!todo.empty()) {
        const PickleNode* n = todo.back();
        todo.pop_back();
        for_children(*n, [&](const PickleNode& c) {
          if (&c == &parent) fail(fmt::format("a {} that contains itself (through its children)", parent.kind_name()));
          if (c.depth > 0 && seen.insert(&c).second) todo.push_back(&c);
        });
      }
    }
    parent.depth = std::max(parent.depth, child->depth + 1);
    check_depth(parent);
  }
  PickleRef pop() {
    if (stack_.size() <= (marks_.empty() ? 0 : marks_.back())) fail("stack underflow");
    PickleRef r = std::move(stack_.back());
    stack_.pop_back();
    return r;
  }
  PickleRef& top() {
    if (stack_.size() <= (marks_.empty() ? 0 : marks_.back())) fail("stack underflow");
    return stack_.back();
  }
  std::vector<PickleRef> pop_mark() {
    if (marks_.empty()) fail("no MARK on the stack");
    const size_t m = marks_.back();
    marks_.pop_back();
    std::vector<PickleRef> items(stack_.begin() + std::ptrdiff_t(m), stack_.end());
    stack_.resize(m);
    return items;
  }
  PickleRef scalar_int(int64_t v) {
    auto n = make(Kind::kInt);
    n->integer = v;
    return n;
  }
  PickleRef string_node(Kind k, std::string s) {
    auto n = make(k);
    n->text = std::move(s);
    return n;
  }
  int64_t long_bytes(uint64_t n) {
    if (n > 8) fail(fmt::format("integer of {} bytes does not fit in 64 bits", n));
    need(n);
    uint64_t v = 0;
    for (uint64_t i = n; i-- > 0;) v = (v << 8) | b_[p_ + i];
    if (n > 0 && n < 8 && (b_[p_ + n - 1] & 0x80)) v |= ~uint64_t(0) << (8 * n);  // sign-extend
    p_ += size_t(n);
    return int64_t(v);
  }
  PickleRef global(const std::string& module, const std::string& name) {
    const std::string full = module + "." + name;
    if (std::find(kAllowedGlobals.begin(), kAllowedGlobals.end(), full) == kAllowedGlobals.end()) {
      fail(fmt::format("the pickle references '{}', which is not an allowed global", full));
    }
    return string_node(Kind::kGlobal, full);
  }
  void memo_put(uint64_t key) { memo_[key] = top(); }
  void memo_get(uint64_t key) {
    const auto it = memo_.find(key);
    if (it == memo_.end()) fail(fmt::format("memo key {} was never stored", key));
    push_existing(it->second);
  }
  PickleRef call(const PickleRef& callable, const PickleRef& args) {
    if (!callable->is(Kind::kGlobal)) fail(fmt::format("REDUCE on a {}, expected a global", callable->kind_name()));
    if (!args->is(Kind::kTuple)) fail(fmt::format("REDUCE arguments are a {}, expected a tuple", args->kind_name()));
    if (callable->text == "collections.OrderedDict") {
      auto d = make(Kind::kDict);
      if (!args->items.empty()) fail("OrderedDict with constructor arguments is not supported");
      return d;
    }
    if (callable->text == "_codecs.encode") {
      if (args->items.size() != 2 || !args->items[0]->is(Kind::kString)) fail("unexpected _codecs.encode arguments");
      // Python 2-compatible pickles store bytes as a latin-1 decoded str; undo it.
      const std::string& u = args->items[0]->text;
      std::string out;
      for (size_t i = 0; i < u.size(); ++i) {
        const uint8_t c = uint8_t(u[i]);
        if (c < 0x80) {
          out.push_back(char(c));
        } else if ((c == 0xc2 || c == 0xc3) && i + 1 < u.size()) {
          out.push_back(char(((c & 0x03) << 6) | (uint8_t(u[++i]) & 0x3f)));
        } else {
          fail("_codecs.encode of a character outside latin-1");
        }
      }
      return string_node(Kind::kBytes, out);
    }
    auto o = make(Kind::kObject);
    o->text = callable->text;
    o->items = args->items;
    return o;
  }

  void step(uint8_t op) {
    switch (op) {
      case 0x80: {  // PROTO
        const auto v = le(1);
        if (v > 5) fail(fmt::format("pickle protocol {} is newer than 5", v));
        break;
      }
      case 0x95: le(8); break;  // FRAME: framing is irrelevant when the whole pickle is in memory
      case 'N': push(make(Kind::kNone)); break;
      case 0x88:
      case 0x89: {
        auto n = make(Kind::kBool);
        n->boolean = op == 0x88;
        push(n);
        break;
      }
      case 'J': push(scalar_int(int32_t(uint32_t(le(4))))); break;
      case 'K': push(scalar_int(int64_t(le(1)))); break;
      case 'M': push(scalar_int(int64_t(le(2)))); break;
      case 0x8a: push(scalar_int(long_bytes(le(1)))); break;
      case 0x8b: push(scalar_int(long_bytes(le(4)))); break;
      case 'I': {
        const std::string s = line();
        if (s == "01" || s == "00") {
          auto n = make(Kind::kBool);
          n->boolean = s == "01";
          push(n);
        } else {
          try {
            push(scalar_int(std::stoll(s)));
          } catch (const std::exception&) {
            fail("bad INT argument '" + s + "'");
          }
        }
        break;
      }
      case 'G': {
        const uint64_t bits = [&] {
          need(8);
          uint64_t v = 0;
          for (int i = 0; i < 8; ++i) v = (v << 8) | b_[p_ + size_t(i)];
          p_ += 8;
          return v;
        }();
        auto n = make(Kind::kFloat);
        std::memcpy(&n->real, &bits, 8);
        push(n);
        break;
      }
      case 'X': push(string_node(Kind::kString, take(le(4)))); break;
      case 0x8c: push(string_node(Kind::kString, take(le(1)))); break;
      case 0x8d: push(string_node(Kind::kString, take(le(8)))); break;
      case 'T': push(string_node(Kind::kString, take(le(4)))); break;
      case 'U': push(string_node(Kind::kString, take(le(1)))); break;
      case 'B': push(string_node(Kind::kBytes, take(le(4)))); break;
      case 'C': push(string_node(Kind::kBytes, take(le(1)))); break;
      case 0x8e:
      case 0x96: push(string_node(Kind::kBytes, take(le(8)))); break;
      case ']': push(make(Kind::kList)); break;
      case '}': push(make(Kind::kDict)); break;
      case ')': push(make(Kind::kTuple)); break;
      case 0x8f: push(make(Kind::kSet)); break;
      case '(': marks_.push_back(stack_.size()); break;
      case 't': {
        auto n = make(Kind::kTuple);
        n->items = pop_mark();
        push(n);
        break;
      }
      case 0x85:
      case 0x86:
      case 0x87: {
        auto n = make(Kind::kTuple);
        const int count = op - 0x84;
        n->items.resize(size_t(count));
        for (int i = count - 1; i >= 0; --i) n->items[size_t(i)] = pop();
        push(n);
        break;
      }
      case 'l': {
        auto n = make(Kind::kList);
        n->items = pop_mark();
        push(n);
        break;
      }
      case 0x91: {
        auto n = make(Kind::kSet);
        n->items = pop_mark();
        push(n);
        break;
      }
      case 'd': {
        auto items = pop_mark();
        if (items.size() % 2) fail("DICT with an odd number of items");
        auto n = make(Kind::kDict);
        for (size_t i = 0; i < items.size(); i += 2) n->entries.emplace_back(items[i], items[i + 1]);
        push(n);
        break;
      }
      case 'a': {
        auto v = pop();
        auto& list = top();
        if (!list->is(Kind::kList)) fail(fmt::format("APPEND to a {}", list->kind_name()));
        adopt(*list, v);
        list->items.push_back(std::move(v));
        break;
      }
      case 'e': {
        auto items = pop_mark();
        auto& list = top();
        if (!list->is(Kind::kList)) fail(fmt::format("APPENDS to a {}", list->kind_name()));
        for (const auto& v : items) adopt(*list, v);
        list->items.insert(list->items.end(), items.begin(), items.end());
        break;
      }
      case 0x90: {
        auto items = pop_mark();
        auto& set = top();
        if (!set->is(Kind::kSet)) fail(fmt::format("ADDITEMS to a {}", set->kind_name()));
        for (const auto& v : items) adopt(*set, v);
        set->items.insert(set->items.end(), items.begin(), items.end());
        break;
      }
      case 's': {
        auto v = pop();
        auto k = pop();
        auto& d = top();
        if (!d->is(Kind::kDict)) fail(fmt::format("SETITEM on a {}", d->kind_name()));
        adopt(*d, k);
        adopt(*d, v);
        d->entries.emplace_back(std::move(k), std::move(v));
        break;
      }
      case 'u': {
        auto items = pop_mark();
        if (items.size() % 2) fail("SETITEMS with an odd number of items");
        auto& d = top();
        if (!d->is(Kind::kDict)) fail(fmt::format("SETITEMS on a {}", d->kind_name()));
        for (const auto& v : items) adopt(*d, v);
        for (size_t i = 0; i < items.size(); i += 2) d->entries.emplace_back(items[i], items[i + 1]);
        break;
      }
      case '0':
        if (!marks_.empty() && marks_.back() == stack_.size()) marks_.pop_back();
        else pop();
        break;
      case '1': pop_mark(); break;
      case '2': push_existing(top()); break;
      case 'q': memo_put(le(1)); break;
      case 'r': memo_put(le(4)); break;
      case 0x94: memo_put(memo_.size()); break;
      case 'p': {
        const std::string s = line();
        try {
          memo_put(std::stoull(s));
        } catch (const std::exception&) {
          fail("bad PUT argument '" + s + "'");
        }
        break;
      }
      case 'h': memo_get(le(1)); break;
      case 'j': memo_get(le(4)); break;
      case 'g': {
        const std::string s = line();
        try {
          memo_get(std::stoull(s));
        } catch (const InputError&) {
          throw;
        } catch (const std::exception&) {
          fail("bad GET argument '" + s + "'");
        }
        break;
      }
      case 'c': {
        const std::string module = line();
        const std::string name = line();
        push(global(module, name));
        break;
      }
      case 0x93: {
        auto name = pop();
        auto module = pop();
        if (!name->is(Kind::kString) || !module->is(Kind::kString)) fail("STACK_GLOBAL needs two strings");
        push(global(module->text, name->text));
        break;
      }
      case 'R': {
        auto args = pop();
        auto callable = pop();
        push(call(callable, args));
        break;
      }
      case 0x81: {
        auto args = pop();
        auto cls = pop();
        push(call(cls, args));
        break;
      }
      case 0x92: {
        auto kwargs = pop();
        auto args = pop();
        auto cls = pop();
        auto o = call(cls, args);
        if (!kwargs->entries.empty()) o->state = kwargs;
        push(o);
        break;
      }
      case 'b': {
        auto state = pop();
        auto& obj = top();
        if (obj->is(Kind::kObject)) {
          adopt(*obj, state);
          obj->state = std::move(state);
        } else if (obj->is(Kind::kDict) && state->is(Kind::kDict)) {
          for (const auto& [k, v] : state->entries) {
            adopt(*obj, k);
            adopt(*obj, v);
          }
          obj->entries.insert(obj->entries.end(), state->entries.begin(), state->entries.end());
        } else {
          fail(fmt::format("BUILD on a {}", obj->kind_name()));
        }
        break;
      }
      case 'Q': {
        auto pid = pop();
        auto n = make(Kind::kPersistent);
        n->state = std::move(pid);
        push(n);
        break;
      }
      case 'P': {
        auto n = make(Kind::kPersistent);
        n->state = string_node(Kind::kString, line());
        push(n);
        break;
      }
      case 0x97:
      case 0x98: fail("out-of-band buffers (protocol 5 NEXT_BUFFER) are not supported");
      default: fail(fmt::format("unsupported opcode 0x{:02x}", op));
    }
  }

  std::span<const uint8_t> b_;
  const std::string& src_;
  size_t p_ = 0;
  size_t op_pos_ = 0;
  std::vector<PickleRef> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, PickleRef> memo_;
};

}  // namespace

const PickleNode* PickleNode::get(std::string_view key) const {
  if (kind != Kind::kDict) return nullptr;
  for (const auto& [k, v] : entries) {
    if (k->kind == Kind::kString && k->text == key) return v.get();
  }
  return nullptr;
}

std::string PickleNode::kind_name() const {
  switch (kind) {
    case Kind::kNone: return "None";
    case Kind::kBool: return "bool";
    case Kind::kInt: return "int";
    case Kind::kFloat: return "float";
    case Kind::kString: return "str";
    case Kind::kBytes: return "bytes";
    case Kind::kList: return "list";
    case Kind::kTuple: return "tuple";
    case Kind::kDict: return "dict";
    case Kind::kSet: return "set";
    case Kind::kGlobal: return "global " + text;
    case Kind::kObject: return "object " + text;
    case Kind::kPersistent: return "persistent id";
  }
  return "?";
}

PickleRef unpickle(std::span<const uint8_t> bytes, const std::string& source) { return Unpickler(bytes, source).run(); }

// ---------------------------------------------------------------------------------------------
namespace {

std::vector<int64_t> int_tuple(const PickleNode& n, const std::string& source, const char* what) {
  if (!n.is(Kind::kTuple) && !n.is(Kind::kList)) throw_input_error("{}: {} is a {}, expected a tuple of ints", source, what, n.kind_name());
  std::vector<int64_t> out;
  for (const auto& i : n.items) {
    if (!i->is(Kind::kInt)) throw_input_error("{}: {} holds a {}, expected ints", source, what, i->kind_name());
    out.push_back(i->integer);
  }
  return out;
}

// numpy.dtype(code, False, True) with BUILD state (3, order, ...) -> DType.
DType numpy_dtype(const PickleNode& n, const std::string& source, bool* big_endian) {
  if (!n.is(Kind::kObject) || n.text != "numpy.dtype" || n.items.empty() || !n.items[0]->is(Kind::kString)) {
    throw_input_error("{}: ndarray dtype is a {}, expected numpy.dtype", source, n.kind_name());
  }
  std::string order = "|";
  if (n.state && n.state->is(Kind::kTuple) && n.state->items.size() >= 2 && n.state->items[1]->is(Kind::kString)) {
    order = n.state->items[1]->text;
  }
  const std::string descr = order + n.items[0]->text;
  const auto t = npy_dtype_from_descr(descr, big_endian);
  if (!t) throw_input_error("{}: unsupported ndarray dtype '{}'", source, descr);
  return *t;
}

NpyArray finish_array(DType t, bool big_endian, std::vector<int64_t> shape, bool fortran, const std::string& bytes,
                      const std::string& source) {
  NpyArray a;
  a.dtype = t;
  a.shape = std::move(shape);
  a.source = source;
  const auto numel = shape_numel(a.shape);
  if (!numel || *numel * dtype_size(t) != bytes.size()) {
    throw_input_error("{}: ndarray of shape {} and dtype {} has {} data bytes", source, shape_string(a.shape), dtype_name(t),
                      bytes.size());
  }
  a.data.assign(bytes.begin(), bytes.end());
  if (big_endian) byteswap_elements(a.data, dtype_size(t));
  if (fortran) a.data = fortran_to_c_order(a.data, a.shape, dtype_size(t));
  return a;
}

}  // namespace

std::optional<NpyArray> ndarray_from_pickle(const PickleNode& n, const std::string& source) {
  if (!n.is(Kind::kObject)) return std::nullopt;
  if (n.text == "numpy.core.multiarray._reconstruct" || n.text == "numpy._core.multiarray._reconstruct") {
    if (!n.state || !n.state->is(Kind::kTuple)) throw_input_error("{}: ndarray without a state tuple", source);
    auto s = n.state->items;
    if (s.size() == 5) s.erase(s.begin());  // version
    if (s.size() != 4) throw_input_error("{}: ndarray state has {} fields, expected 4 or 5", source, s.size());
    bool big = false;
    const DType t = numpy_dtype(*s[1], source, &big);
    if (!s[2]->is(Kind::kBool)) throw_input_error("{}: ndarray is_fortran is a {}", source, s[2]->kind_name());
    if (!s[3]->is(Kind::kBytes) && !s[3]->is(Kind::kString)) {
      throw_input_error("{}: ndarray data is a {} (object arrays are not supported)", source, s[3]->kind_name());
    }
    return finish_array(t, big, int_tuple(*s[0], source, "ndarray shape"), s[2]->boolean, s[3]->text, source);
  }
  if (n.text == "numpy.core.numeric._frombuffer" || n.text == "numpy._core.numeric._frombuffer") {
    if (n.items.size() != 4 || !n.items[0]->is(Kind::kBytes) || !n.items[3]->is(Kind::kString)) {
      throw_input_error("{}: unexpected _frombuffer arguments", source);
    }
    bool big = false;
    const DType t = numpy_dtype(*n.items[1], source, &big);
    return finish_array(t, big, int_tuple(*n.items[2], source, "ndarray shape"), n.items[3]->text == "F", n.items[0]->text,
                        source);
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
bool is_torch_tensor(const PickleNode& n) {
  return n.is(Kind::kObject) && (n.text == "torch._utils._rebuild_tensor_v2" || n.text == "torch._utils._rebuild_parameter" ||
                                 n.text == "torch._utils._rebuild_parameter_with_state");
}

bool TorchTensor::is_contiguous() const {
  int64_t expected = 1;
  for (size_t j = shape.size(); j-- > 0;) {
    if (shape[j] != 1 && strides[j] != expected) return false;
    expected *= shape[j];
  }
  return true;
}

std::vector<uint8_t> TorchTensor::contiguous_bytes() const {
  const size_t elem = dtype_size(dtype);
  const uint64_t n = numel();
  std::vector<uint8_t> out(n * elem);
  if (n == 0) return out;
  if (is_contiguous()) {
    std::memcpy(out.data(), storage.data() + uint64_t(storage_offset) * elem, out.size());
    return out;
  }
  const size_t rank = shape.size();
  std::vector<int64_t> idx(rank, 0);
  for (uint64_t c = 0; c < n; ++c) {
    int64_t at = storage_offset;
    for (size_t j = 0; j < rank; ++j) at += idx[j] * strides[j];
    std::memcpy(out.data() + c * elem, storage.data() + uint64_t(at) * elem, elem);
    for (size_t j = rank; j-- > 0;) {
      if (++idx[j] < shape[j]) break;
      idx[j] = 0;
    }
  }
  return out;
}

namespace {

std::optional<DType> storage_dtype(const std::string& name) {
  static const std::map<std::string, DType> kTypes = {
      {"torch.FloatStorage", DType::kF32}, {"torch.DoubleStorage", DType::kF64}, {"torch.HalfStorage", DType::kF16},
      {"torch.BFloat16Storage", DType::kBF16}, {"torch.LongStorage", DType::kI64}, {"torch.IntStorage", DType::kI32},
      {"torch.ShortStorage", DType::kI16}, {"torch.CharStorage", DType::kI8}, {"torch.ByteStorage", DType::kU8},
      {"torch.BoolStorage", DType::kBool},
  };
  const auto it = kTypes.find(name);
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

void collect_persistent(const PickleNode& n, std::set<const PickleNode*>& seen, std::vector<const PickleNode*>& out) {
  if (!seen.insert(&n).second) return;
  if (n.is(Kind::kPersistent)) out.push_back(&n);
  for (const auto& i : n.items) collect_persistent(*i, seen, out);
  for (const auto& [k, v] : n.entries) {
    collect_persistent(*k, seen, out);
    collect_persistent(*v, seen, out);
  }
  if (n.state) collect_persistent(*n.state, seen, out);
}

}  // namespace

TorchCheckpoint TorchCheckpoint::open(const fs::path& path) {
  TorchCheckpoint c;
  c.zip_ = ZipReader::open(path);
  const std::string file = path.string();
  for (const auto& e : c.zip_.entries()) {
    if (e.name.ends_with("/data.pkl") && std::count(e.name.begin(), e.name.end(), '/') == 1) {
      c.prefix_ = e.name.substr(0, e.name.size() - 8);
    }
  }
  if (c.prefix_.empty()) throw_input_error("{}: not a torch zip checkpoint (no '<name>/data.pkl' entry)", file);
  if (const ZipEntry* bo = c.zip_.find(c.prefix_ + "byteorder")) {
    const auto v = c.zip_.read(*bo);
    const std::string order(v.begin(), v.end());
    if (order != "little") throw_input_error("{}: checkpoint byte order is '{}', only 'little' is supported", file, order);
  }
  const std::string pkl_name = c.prefix_ + "data.pkl";
  c.root_ = unpickle(c.zip_.read(pkl_name), file + ":" + pkl_name);
  std::set<const PickleNode*> seen;
  std::vector<const PickleNode*> pids;
  collect_persistent(*c.root_, seen, pids);
  for (const PickleNode* p : pids) {
    const PickleNode& id = *p->state;
    if (!id.is(Kind::kTuple) || id.items.size() < 5 || !id.items[0]->is(Kind::kString) || id.items[0]->text != "storage" ||
        !id.items[1]->is(Kind::kGlobal) || !id.items[2]->is(Kind::kString) || !id.items[4]->is(Kind::kInt)) {
      throw_input_error("{}: unexpected persistent id (expected ('storage', type, key, location, numel))", file);
    }
    const auto dtype = storage_dtype(id.items[1]->text);
    if (!dtype) throw_input_error("{}: unsupported storage type '{}'", file, id.items[1]->text);
    const std::string key = id.items[2]->text;
    if (c.storages_.count(key)) continue;
    const std::string entry_name = c.prefix_ + "data/" + key;
    const ZipEntry* e = c.zip_.find(entry_name);
    if (e == nullptr) throw_input_error("{}: storage '{}' is missing (no entry '{}')", file, key, entry_name);
    std::span<const uint8_t> bytes;
    if (e->method == 0) {
      bytes = c.zip_.stored_view(*e);
    } else {
      auto& owned = c.owned_[key];
      owned = c.zip_.read(*e);
      bytes = owned;
    }
    const int64_t numel = id.items[4]->integer;
    if (numel < 0 || uint64_t(numel) * dtype_size(*dtype) != bytes.size()) {
      throw_input_error("{}: storage '{}' has {} bytes, expected {} elements of {}", file, key, bytes.size(), numel,
                        dtype_name(*dtype));
    }
    c.storages_[key] = {*dtype, bytes};
  }
  return c;
}

TorchTensor TorchCheckpoint::tensor_from(const PickleNode& n, const std::string& name) const {
  const std::string where = fmt::format("{}: tensor '{}'", path().string(), name);
  if (n.text == "torch._utils._rebuild_parameter" || n.text == "torch._utils._rebuild_parameter_with_state") {
    if (n.items.size() < 2 || !is_torch_tensor(*n.items[0])) throw_input_error("{}: malformed parameter", where);
    TorchTensor t = tensor_from(*n.items[0], name);
    if (n.items[1]->is(Kind::kBool)) t.requires_grad = n.items[1]->boolean;
    return t;
  }
  if (n.items.size() < 4 || !n.items[0]->is(Kind::kPersistent) || !n.items[1]->is(Kind::kInt)) {
    throw_input_error("{}: malformed _rebuild_tensor_v2 arguments", where);
  }
  TorchTensor t;
  const PickleNode& id = *n.items[0]->state;
  t.storage_key = id.items[2]->text;
  const auto& [dtype, bytes] = storages_.at(t.storage_key);
  t.dtype = dtype;
  t.storage = bytes;
  t.storage_offset = n.items[1]->integer;
  t.shape = int_tuple(*n.items[2], where, "size");
  t.strides = int_tuple(*n.items[3], where, "stride");
  if (n.items.size() > 4 && n.items[4]->is(Kind::kBool)) t.requires_grad = n.items[4]->boolean;
  if (t.shape.size() != t.strides.size()) {
    throw_input_error("{}: size {} and stride {} differ in rank", where, shape_string(t.shape), shape_string(t.strides));
  }
  if (!shape_numel(t.shape)) throw_input_error("{}: bad size {}", where, shape_string(t.shape));
  const int64_t storage_numel = int64_t(bytes.size() / dtype_size(dtype));
  // Its contiguous copy must be allocatable: size (2^31, 2^31) with stride (0, 0) is 2^62
  // elements from a one-element storage.
  if (uint64_t(t.numel()) > kMaxTorchTensorBytes / dtype_size(dtype))
    throw_input_error("{}: size {} is {} elements, more than this reader accepts ({} bytes per tensor)", where,
                      shape_string(t.shape), t.numel(), kMaxTorchTensorBytes);
  if (t.numel() > 0) {
    // The last element reached, in overflow-checked arithmetic (a stride of 2^62 + 2^40 wrapped).
    int64_t last = t.storage_offset;
    bool overflow = false;
    for (size_t j = 0; j < t.shape.size(); ++j) {
      if (t.strides[j] < 0) throw_input_error("{}: negative stride {}", where, shape_string(t.strides));
      int64_t reach = 0;
      overflow = overflow || __builtin_mul_overflow(t.shape[j] - 1, t.strides[j], &reach) ||
                 __builtin_add_overflow(last, reach, &last);
    }
    if (overflow)
      throw_input_error("{}: size {} stride {} offset {} reach beyond 2^63 elements", where, shape_string(t.shape),
                        shape_string(t.strides), t.storage_offset);
    if (t.storage_offset < 0 || last >= storage_numel) {
      throw_input_error("{}: size {} stride {} offset {} reach element {}, but storage '{}' has {}", where,
                        shape_string(t.shape), shape_string(t.strides), t.storage_offset, last, t.storage_key, storage_numel);
    }
  }
  return t;
}

std::map<std::string, TorchTensor> TorchCheckpoint::state_dict(const std::string& key_path) const {
  const PickleNode* node = root_.get();
  if (!key_path.empty()) {
    size_t start = 0;
    while (start <= key_path.size()) {
      const size_t dot = key_path.find('.', start);
      const std::string key = key_path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
      const PickleNode* next = node->get(key);
      if (next == nullptr) throw_input_error("{}: checkpoint has no dict entry '{}' (in '{}')", path().string(), key, key_path);
      node = next;
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
  }
  if (!node->is(Kind::kDict)) {
    throw_input_error("{}: '{}' has type {}, expected a dict of tensors", path().string(), key_path.empty() ? "<root>" : key_path,
                      node->kind_name());
  }
  std::map<std::string, TorchTensor> out;
  const std::function<void(const PickleNode&, const std::string&)> walk = [&](const PickleNode& d, const std::string& prefix) {
    for (const auto& [k, v] : d.entries) {
      if (!k->is(Kind::kString)) continue;
      const std::string name = prefix + k->text;
      if (is_torch_tensor(*v)) out.emplace(name, tensor_from(*v, name));
      else if (v->is(Kind::kDict)) walk(*v, name + ".");
    }
  };
  walk(*node, "");
  return out;
}

}  // namespace host3r::core
