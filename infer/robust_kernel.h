#pragma once
// IRLS weights of the robust kernels used by rotation and translation averaging: the weight
// w(r) = rho'(r) / r of residual r >= 0 at scale c > 0.
//   Huber:          w = 1 for r <= c, c / r beyond.
//   Geman-McClure:  rho = r^2 c^2 / (2 (c^2 + r^2)),  w = (c^2 / (c^2 + r^2))^2.
namespace host3r::infer {

enum class RobustKernel { kNone, kHuber, kGemanMcClure };

const char* robust_kernel_name(RobustKernel kernel);

inline double robust_weight(RobustKernel kernel, double r, double c) {
  switch (kernel) {
    case RobustKernel::kNone: return 1.0;
    case RobustKernel::kHuber: return r <= c ? 1.0 : c / r;
    case RobustKernel::kGemanMcClure: {
      const double q = c * c / (c * c + r * r);
      return q * q;
    }
  }
  return 1.0;
}

}  // namespace host3r::infer
