#pragma once
// A minimal, safe unpickler (Python pickle protocols 2-5) and a reader for PyTorch zip
// checkpoints (torch.save since 1.6: "<name>/data.pkl" + "<name>/data/<key>" storages).
//
// Safety: nothing is executed. GLOBAL / STACK_GLOBAL may only name callables from a fixed
// whitelist (kAllowedGlobals below); anything else is an InputError naming it. REDUCE /
// NEWOBJ / BUILD make generic kObject nodes (callable name, args, state) instead of calling
// anything, except for the few callables with a data meaning (collections.OrderedDict ->
// kDict, _codecs.encode(s, "latin1") -> kBytes). Persistent ids (BINPERSID) become
// kPersistent nodes holding the id; the torch reader resolves them to storages.
// Supported opcodes: everything protocols 2-5 emit except out-of-band buffers
// (NEXT_BUFFER / READONLY_BUFFER) and the text-mode protocol-0 forms of strings.
// Values are shared nodes (memo references alias, as in Python). A container that would
// contain itself (directly or through others) and nesting deeper than kMaxPickleDepth are
// InputErrors raised while parsing (checkpoints contain neither; both would otherwise crash
// the recursive readers and destructors).
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/io/dtype.h"
#include "core/io/npy.h"
#include "core/io/zip.h"
#include "core/util/fs.h"

namespace host3r::core {

struct PickleNode;
using PickleRef = std::shared_ptr<PickleNode>;

inline constexpr int kMaxPickleDepth = 1000;
// A torch tensor record whose contiguous copy would exceed this is refused (8 GiB; ViT-L's
// largest tensor is ~4 MB).
inline constexpr uint64_t kMaxTorchTensorBytes = uint64_t(1) << 33;

struct PickleNode {
  enum class Kind { kNone, kBool, kInt, kFloat, kString, kBytes, kList, kTuple, kDict, kSet, kGlobal, kObject, kPersistent };
  Kind kind = Kind::kNone;
  bool boolean = false;
  int64_t integer = 0;  // kInt (values beyond 64 bits are an InputError)
  double real = 0;      // kFloat
  std::string text;     // kString (UTF-8), kBytes (raw), kGlobal and kObject ("module.name")
  std::vector<PickleRef> items;                         // kList, kTuple, kSet; kObject: args
  std::vector<std::pair<PickleRef, PickleRef>> entries;  // kDict, in insertion order
  PickleRef state;                                      // kObject: BUILD state (or null); kPersistent: the id
  int depth = 0;  // longest chain of nodes below this one (0: no children)

  bool is(Kind k) const { return kind == k; }
  // Dict lookup by string key; nullptr when absent (or not a dict).
  const PickleNode* get(std::string_view key) const;
  std::string kind_name() const;
};

// The callables GLOBAL may name.
extern const std::vector<std::string_view> kAllowedGlobals;

// Parses one pickle; `source` names it in messages ("ckpt.pth:archive/data.pkl").
PickleRef unpickle(std::span<const uint8_t> bytes, const std::string& source);

// Converts a numpy.ndarray pickle (protocol 2-4 _reconstruct + BUILD, or protocol 5
// _frombuffer) to an NpyArray; nullopt when `node` is not an ndarray. Malformed -> InputError.
std::optional<NpyArray> ndarray_from_pickle(const PickleNode& node, const std::string& source);

// One tensor of a torch checkpoint. Elements are dtype values in `storage` (the whole storage,
// shared by views); element (i0..ik) is at storage_offset + sum(i_j * strides[j]).
struct TorchTensor {
  DType dtype = DType::kF32;
  std::vector<int64_t> shape;
  std::vector<int64_t> strides;  // in elements
  int64_t storage_offset = 0;    // in elements
  std::string storage_key;       // "<name>/data/<key>" entry
  std::span<const uint8_t> storage;
  bool requires_grad = false;

  uint64_t numel() const { return *shape_numel(shape); }
  bool is_contiguous() const;
  // The elements in C order (copies, gathering strided views).
  std::vector<uint8_t> contiguous_bytes() const;
  std::vector<float> to_f32() const { const auto b = contiguous_bytes(); return core::to_f32(dtype, b); }
};

class TorchCheckpoint {
 public:
  // Opens a torch zip checkpoint: checks byteorder, unpickles data.pkl, maps every storage
  // and validates every tensor's extent against its storage.
  static TorchCheckpoint open(const fs::path& path);
  const fs::path& path() const { return zip_.path(); }
  const PickleNode& root() const { return *root_; }
  // The tensors of the dict at `key_path` (e.g. "model"; "" = the root), keyed by their dict
  // key; nested dicts are flattened with '.' joins. Non-tensor values are skipped.
  // InputError when the path does not lead to a dict.
  std::map<std::string, TorchTensor> state_dict(const std::string& key_path = "") const;

 private:
  TorchTensor tensor_from(const PickleNode& node, const std::string& name) const;
  ZipReader zip_;
  std::string prefix_;  // "archive/"
  PickleRef root_;
  std::map<std::string, std::pair<DType, std::span<const uint8_t>>> storages_;
  std::map<std::string, std::vector<uint8_t>> owned_;  // inflated storages of deflated entries
};

// True when `node` is a tensor (torch._utils._rebuild_tensor_v2 or _rebuild_parameter).
bool is_torch_tensor(const PickleNode& node);

}  // namespace host3r::core
