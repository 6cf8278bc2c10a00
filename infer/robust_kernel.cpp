#include "infer/robust_kernel.h"

namespace host3r::infer {

const char* robust_kernel_name(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::kNone: return "none";
    case RobustKernel::kHuber: return "huber";
    case RobustKernel::kGemanMcClure: return "geman_mcclure";
  }
  return "unknown";
}

}  // namespace host3r::infer
