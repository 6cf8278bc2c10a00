#pragma once
// The central list of autograd operations (ggml style): every node of the graph records which
// op produced it; names are used by profiles, error messages and tests. kCount stays last: a new
// op needs a name in op_kind.cpp (static_assert) and a case in op_table_test.cpp, which fails for
// any value in [0, kCount) without one.
#include <cstdint>

namespace host3r::nn {

enum class OpKind : int32_t {
  kLeaf,
  kAdd,
  kSub,
  kMul,
  kDiv,
  kNeg,
  kExp,
  kLog,
  kExpm1,
  kSqrt,
  kPow,
  kAbs,
  kRelu,
  kGelu,
  kSigmoid,
  kTanh,
  kClampMin,
  kSum,
  kMean,
  kMax,
  kNorm,
  kMatmul,
  kLinear,
  kReshape,
  kPermute,
  kSlice,
  kExpand,
  kContiguous,
  kConcat,
  kPad,
  kLayerNorm,
  kSoftmax,
  kAttention,
  kRope2d,
  kConv2d,
  kConvTranspose2d,
  kUpsampleBilinear,
  kWhere,
  kMaskedSelect,
  kIndexRows,
  kPolarRotation,
  kCheckpoint,
  kCount
};

// "add", "layer_norm", ...
const char* op_name(OpKind op);

}  // namespace host3r::nn
