#include "nn/autograd/op_kind.h"

#include <array>
#include <cstddef>

namespace host3r::nn {
namespace {

constexpr std::array kOpNames = {
    "leaf",   "add",     "sub",        "mul",       "div",     "neg",       "exp",
    "log",    "expm1",   "sqrt",       "pow",       "abs",     "relu",      "gelu",
    "sigmoid", "tanh",   "clamp_min",  "sum",       "mean",    "max",       "norm",
    "matmul", "linear",  "reshape",    "permute",   "slice",   "expand",    "contiguous",
    "concat", "pad",     "layer_norm", "softmax",   "attention", "rope2d",  "conv2d",
    "conv_transpose2d",  "upsample_bilinear", "where", "masked_select",
    "index_rows",       "polar_rotation",
    "checkpoint",
};
static_assert(kOpNames.size() == static_cast<std::size_t>(OpKind::kCount),
              "every OpKind needs a name in kOpNames");

}  // namespace

const char* op_name(OpKind op) {
  const auto i = static_cast<std::size_t>(op);
  return i < kOpNames.size() ? kOpNames[i] : "invalid";
}

}  // namespace host3r::nn
