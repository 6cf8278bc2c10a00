// Cross-checks against files that Debian's /usr/bin/python3 (torch 1.13, numpy) writes at test
// time, and files we write that numpy (and a plain-Python safetensors parser) read back.
// Label "torch"; skipped when /usr/bin/python3 lacks torch or numpy.
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>

#include "core/io/inspect.h"
#include "core/io/io_test_util.h"
#include "core/io/npy.h"
#include "core/io/pickle.h"
#include "core/io/safetensors.h"

namespace host3r::core {
namespace {

using testing::TempDir;
using testing::throws_input_error;

bool have_torch() { return std::system("/usr/bin/python3 -c 'import torch, numpy' > /dev/null 2>&1") == 0; }

int run_python(const fs::path& dir, const std::string& script) {
  write_file_atomic(dir / "script.py", std::string_view(script));
  return std::system(("cd '" + dir.string() + "' && /usr/bin/python3 script.py").c_str());
}

const char* kWriteScript = R"PY(
import argparse, collections, pickle
import numpy as np
import torch
torch.manual_seed(0)
w = torch.randn(3, 4)
state = collections.OrderedDict()
state['w'] = w
state['i'] = torch.arange(6, dtype=torch.int64).reshape(2, 3)
state['h'] = torch.linspace(-2, 2, 5).half()
state['bf'] = torch.linspace(-1, 3, 7).bfloat16()
state['view'] = w[:, 1]          # strided view sharing w's storage
state['t'] = w.t()               # transposed view
state['mask'] = torch.tensor([True, False, True])
state['p'] = torch.nn.Parameter(torch.ones(2, 2) * 3)
state['nested'] = {'d': torch.tensor([1.5, 2.5], dtype=torch.float64)}
torch.save(state, 'state.pth')
for k, v in state.items():
    if isinstance(v, dict):
        continue
    np.save('expect_' + k + '.npy', v.detach().to(torch.float64).numpy())
lin = torch.nn.Linear(4, 2)
torch.save({'model': lin.state_dict(), 'args': argparse.Namespace(lr=0.1, name='x'), 'epoch': 3}, 'ckpt.pth')
np.save('expect_lin.npy', lin.weight.detach().numpy())
a = np.arange(12, dtype=np.float32).reshape(3, 4)
for proto in (2, 3, 4, 5):
    with open('arr%d.pkl' % proto, 'wb') as f:
        pickle.dump({'a': a, 'f': np.asfortranarray(a), 'be': np.arange(3, dtype='>i4'), 'n': 7}, f, protocol=proto)
np.save('c.npy', a)
np.save('f.npy', np.asfortranarray(a))
np.save('be.npy', np.arange(3, dtype='>f8'))
np.save('b.npy', np.array([True, False]))
np.savez('s.npz', a=a, i=np.arange(5, dtype=np.int64))
np.savez_compressed('z.npz', a=a, i=np.arange(5, dtype=np.int64))
# Corrupt variants of a small checkpoint.
import zipfile
torch.save({'w': torch.zeros(4, 4)}, 'ok.pth')
src = zipfile.ZipFile('ok.pth')
def rewrite(name, drop=None, replace=None):
    with zipfile.ZipFile(name, 'w') as out:
        for info in src.infolist():
            if drop and info.filename.endswith(drop):
                continue
            data = src.read(info.filename)
            if replace and info.filename.endswith(replace[0]):
                data = replace[1](data)
            out.writestr(info.filename, data)
rewrite('nostorage.pth', drop='data/0')
rewrite('short.pth', replace=('data/0', lambda d: d[:32]))
rewrite('evil.pth', replace=('data.pkl', lambda d: d.replace(b'ctorch._utils\n_rebuild_tensor_v2', b'cos\nsystem\n'.ljust(32, b' '))))
open('trunc.pth', 'wb').write(open('ok.pth', 'rb').read()[:300])
# Hostile tensor records over ok.pth's 16-float storage: a stride whose reach overflows int64,
# and a size of 2^62 elements with zero strides (its contiguous copy cannot be allocated).
import collections, io, pickle
class _Storage: pass
class _Tensor:
    def __init__(self, size, stride): self.size, self.stride = size, stride
    def __reduce__(self):
        return (torch._utils._rebuild_tensor_v2, (_Storage(), 0, self.size, self.stride, False, collections.OrderedDict()))
class _Pickler(pickle.Pickler):
    def persistent_id(self, obj):
        return ('storage', torch.FloatStorage, '0', 'cpu', 16) if isinstance(obj, _Storage) else None
def hostile(name, size, stride):
    buf = io.BytesIO()
    _Pickler(buf, protocol=2).dump({'w': _Tensor(size, stride)})
    rewrite(name, replace=('data.pkl', lambda d: buf.getvalue()))
hostile('bigstride.pth', (4, 2), (2**62 + 2**40, 1))
hostile('broadcast.pth', (2**31, 2**31), (0, 0))
)PY";

// Runs the torch script once for the whole suite (importing torch takes seconds).
class TorchInterop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!have_torch()) return;
    dir_ = std::make_unique<TempDir>("torch_suite");
    written_ = run_python(dir_->path(), kWriteScript) == 0;
  }
  static void TearDownTestSuite() { dir_.reset(); }
  void SetUp() override {
    if (!dir_) GTEST_SKIP() << "/usr/bin/python3 lacks torch or numpy";
    ASSERT_TRUE(written_) << "the python script failed";
  }
  static fs::path at(const std::string& name) { return *dir_ / name; }
  static inline std::unique_ptr<TempDir> dir_;
  static inline bool written_ = false;
};

std::vector<double> expected(const fs::path& dir, const std::string& name) {
  return read_npy(dir / ("expect_" + name + ".npy")).as<double>();
}

std::vector<double> as_f64(const TorchTensor& t) { return to_f64(t.dtype, t.contiguous_bytes()); }

TEST_F(TorchInterop, ReadsTorchZipCheckpoints) {
  const TempDir& dir = *dir_;
  const auto ckpt = TorchCheckpoint::open(dir / "state.pth");
  const auto sd = ckpt.state_dict();
  for (const std::string name : {"w", "i", "h", "bf", "view", "t", "mask", "p"}) {
    ASSERT_TRUE(sd.count(name)) << name;
    EXPECT_EQ(as_f64(sd.at(name)), expected(dir.path(), name)) << name;
  }
  EXPECT_EQ(sd.at("w").dtype, DType::kF32);
  EXPECT_EQ(sd.at("i").dtype, DType::kI64);
  EXPECT_EQ(sd.at("h").dtype, DType::kF16);
  EXPECT_EQ(sd.at("bf").dtype, DType::kBF16);
  EXPECT_EQ(sd.at("mask").dtype, DType::kBool);
  EXPECT_EQ(sd.at("view").shape, std::vector<int64_t>{3});
  EXPECT_EQ(sd.at("view").strides, std::vector<int64_t>{4});
  EXPECT_EQ(sd.at("view").storage_offset, 1);
  EXPECT_FALSE(sd.at("t").is_contiguous());
  EXPECT_EQ(sd.at("view").storage_key, sd.at("w").storage_key);
  EXPECT_TRUE(sd.at("p").requires_grad);
  EXPECT_EQ(as_f64(sd.at("nested.d")), (std::vector<double>{1.5, 2.5}));

  const auto c2 = TorchCheckpoint::open(dir / "ckpt.pth");
  EXPECT_EQ(c2.root().get("epoch")->integer, 3);
  const PickleNode* args = c2.root().get("args");
  ASSERT_NE(args, nullptr);
  EXPECT_EQ(args->text, "argparse.Namespace");
  EXPECT_EQ(args->state->get("lr")->real, 0.1);
  const auto model = c2.state_dict("model");
  ASSERT_EQ(model.size(), 2u);
  EXPECT_EQ(model.at("weight").shape, (std::vector<int64_t>{2, 4}));
  const auto lw = as_f64(model.at("weight"));
  const auto ew = read_npy(dir / "expect_lin.npy").to_f64();
  EXPECT_EQ(lw, ew);
  const std::string summary = inspect_file(dir / "ckpt.pth", {.stats = true});
  for (const std::string part : {"root dict", "epoch: 3", "args: object argparse.Namespace", "2 tensors, 10 elements",
                                 "model.weight  f32 [2,4]  min", "model.bias  f32 [2]"}) {
    EXPECT_NE(summary.find(part), std::string::npos) << part << " not in\n" << summary;
  }
  EXPECT_TRUE(throws_input_error([&] { c2.state_dict("optimizer"); }, {"ckpt.pth", "no dict entry 'optimizer'"}));
  EXPECT_TRUE(throws_input_error([&] { c2.state_dict("epoch"); }, {"ckpt.pth", "'epoch' has type int"}));
}

TEST_F(TorchInterop, CorruptCheckpointsAreInputErrors) {
  const TempDir& dir = *dir_;
  EXPECT_NO_THROW(TorchCheckpoint::open(dir / "ok.pth"));
  EXPECT_TRUE(throws_input_error([&] { TorchCheckpoint::open(dir / "nostorage.pth"); }, {"nostorage.pth", "storage '0' is missing"}));
  EXPECT_TRUE(throws_input_error([&] { TorchCheckpoint::open(dir / "short.pth"); }, {"short.pth", "storage '0' has 32 bytes"}));
  EXPECT_TRUE(throws_input_error([&] { TorchCheckpoint::open(dir / "evil.pth"); }, {"evil.pth", "not an allowed global"}));
  EXPECT_TRUE(throws_input_error([&] { TorchCheckpoint::open(dir / "trunc.pth"); }, {"trunc.pth"}));
  EXPECT_TRUE(throws_input_error([&] { TorchCheckpoint::open(dir / "bigstride.pth").state_dict(""); },
                                 {"bigstride.pth", "reach beyond 2^63 elements"}));
  EXPECT_TRUE(throws_input_error([&] { TorchCheckpoint::open(dir / "broadcast.pth").state_dict(""); },
                                 {"broadcast.pth", "more than this reader accepts"}));
}

TEST_F(TorchInterop, NumpyFilesAndPicklesBothWays) {
  const TempDir& dir = *dir_;
  std::vector<float> a(12);
  for (int i = 0; i < 12; ++i) a[size_t(i)] = float(i);
  const std::vector<int64_t> shape = {3, 4};
  for (int proto = 2; proto <= 5; ++proto) {
    const auto bytes = read_file_bytes(dir / ("arr" + std::to_string(proto) + ".pkl"));
    const auto root = unpickle(bytes, "arr.pkl");
    for (const char* key : {"a", "f"}) {
      const auto arr = ndarray_from_pickle(*root->get(key), "arr.pkl");
      ASSERT_TRUE(arr.has_value()) << proto;
      EXPECT_EQ(arr->shape, shape);
      EXPECT_EQ(arr->as<float>(), a) << "protocol " << proto << " key " << key;
    }
    EXPECT_EQ(ndarray_from_pickle(*root->get("be"), "arr.pkl")->as<int32_t>(), (std::vector<int32_t>{0, 1, 2}));
    EXPECT_FALSE(ndarray_from_pickle(*root->get("n"), "arr.pkl").has_value());
  }
  EXPECT_EQ(read_npy(dir / "c.npy").as<float>(), a);
  EXPECT_EQ(read_npy(dir / "f.npy").as<float>(), a);
  EXPECT_EQ(read_npy(dir / "be.npy").as<double>(), (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(read_npy(dir / "b.npy").dtype, DType::kBool);
  for (const char* name : {"s.npz", "z.npz"}) {
    const auto z = NpzFile::open(dir / name);
    EXPECT_EQ(z.read("a").as<float>(), a);
    EXPECT_EQ(z.read("i").as<int64_t>(), (std::vector<int64_t>{0, 1, 2, 3, 4}));
  }

  // Our writers, read by numpy and by an independent safetensors parser.
  write_npy(dir / "ours.npy", NpyArray::from<float>(shape, a));
  NpzWriter npz;
  npz.add<float>("a", shape, a);
  npz.add<int32_t>("i", {2}, std::vector<int32_t>{-1, 9});
  npz.write(dir / "ours.npz");
  npz.write(dir / "ours_stored.npz", false);
  SafetensorsWriter st;
  st.add<float>("a", shape, a);
  st.add_f32_as("h", DType::kF16, {2}, std::vector<float>{0.5f, -3.0f});
  st.set_metadata("format", "pt");
  st.write(dir / "ours.safetensors");
  ASSERT_EQ(run_python(dir.path(), R"PY(
import json, struct
import numpy as np
a = np.arange(12, dtype=np.float32).reshape(3, 4)
assert np.array_equal(np.load('ours.npy'), a) and np.load('ours.npy').dtype == np.float32
for name in ('ours.npz', 'ours_stored.npz'):
    z = np.load(name)
    assert np.array_equal(z['a'], a) and list(z['i']) == [-1, 9] and z['i'].dtype == np.int32, name
raw = open('ours.safetensors', 'rb').read()
n = struct.unpack('<Q', raw[:8])[0]
header = json.loads(raw[8:8 + n])
data = raw[8 + n:]
assert header['__metadata__'] == {'format': 'pt'}
b, e = header['a']['data_offsets']
assert header['a']['dtype'] == 'F32' and header['a']['shape'] == [3, 4]
assert np.array_equal(np.frombuffer(data[b:e], dtype='<f4').reshape(3, 4), a)
b, e = header['h']['data_offsets']
assert list(np.frombuffer(data[b:e], dtype='<f2')) == [0.5, -3.0]
)PY"), 0);
}

}  // namespace
}  // namespace host3r::core
