#pragma once
// The central list of autograd operations (ggml style): every node of the graph records which
// op produced it; names are used by profiles, error messages and tests.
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
  kCheckpoint,
  kCount
};

// "add", "layer_norm", ...
const char* op_name(OpKind op);

}  // namespace host3r::nn
