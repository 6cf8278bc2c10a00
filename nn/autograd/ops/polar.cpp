// Nearest rotation of a 3x3 matrix (the rotation factor of its polar decomposition, with the
// reflection corrected: Kabsch / Umeyama). Per matrix, in double: M = U S V^T (Eigen's Jacobi
// SVD); D = diag(1, 1, det(U V^T)); R = U D V^T maximises tr(R^T M) over SO(3).
//
// Backward. Absorb D: U' = U D, s' = (s1, s2, d s3), so M = U' diag(s') V^T and R = U' V^T.
// With M = R P (P = V diag(s') V^T symmetric), R^T dR = A is antisymmetric and, in V's basis,
// X = U'^T dM V satisfies X - X^T = A~ S' + S' A~, i.e. A~_ij = (X_ij - X_ji) / (s'_i + s'_j)
// and dR = U' A~ V^T. The adjoint of a gradient G = dL/dR: G~ = U'^T G V,
// (dL/dX)_ij = (G~_ij - G~_ji) / (s'_i + s'_j) (zero diagonal), dL/dM = U' (dL/dX) V^T.
// s'_i + s'_j is 0 only where the nearest rotation is not unique (e.g. rank <= 1, or a
// reflection whose two smallest singular values are equal); the sum is then clamped to
// kMinGap times the largest singular value, so the gradient stays finite there. A matrix with a
// NaN or inf entry gives NaN (result and gradient), which the trainer's non-finite guard skips.
#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "nn/autograd/graph.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

constexpr double kMinGap = 1e-9;

struct Factors {
  Eigen::Matrix3d u, v;  // u = U D (det(u v^T) = +1)
  Eigen::Vector3d s;     // signed singular values s'
  bool finite = true;    // false: the input had a NaN or inf (result and gradient NaN)
};

Factors factor(const float* m) {
  Eigen::Matrix3d a;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a(i, j) = double(m[3 * i + j]);
  if (!a.allFinite()) {
    // Eigen's SVD returns finite-looking factors for a NaN input: say it instead.
    Factors f;
    f.finite = false;
    return f;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Factors f{svd.matrixU(), svd.matrixV(), svd.singularValues()};
  if ((f.u * f.v.transpose()).determinant() < 0) {
    f.u.col(2) = -f.u.col(2);
    f.s(2) = -f.s(2);
  }
  return f;
}

}  // namespace

Tensor polar_rotation(const Tensor& m) {
  if (!m.defined() || m.ndim() < 2 || m.size(-1) != 3 || m.size(-2) != 3)
    throw ShapeError(fmt::format("polar_rotation: input {} (expected [..., 3, 3])", shape_str(m)));
  const Tensor mc = m.detach().contiguous();
  const int64_t count = mc.numel() / 9;
  Tensor r = Tensor::empty(m.shape());
  std::vector<Factors> factors(static_cast<size_t>(count));
  const float* pm = mc.data();
  float* pr = r.data();
  for (int64_t b = 0; b < count; ++b) {
    Factors& f = factors[size_t(b)] = factor(pm + 9 * b);
    const Eigen::Matrix3d rot =
        f.finite ? Eigen::Matrix3d(f.u * f.v.transpose()) : Eigen::Matrix3d::Constant(std::nan(""));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) pr[9 * b + 3 * i + j] = float(rot(i, j));
  }
  if (needs_graph({&m})) {
    record(r, OpKind::kPolarRotation, {m}, [factors = std::move(factors), shape = m.shape()](const Tensor& g,
                                                                                            InputGrads& grads) {
      const Tensor gc = g.contiguous();
      Tensor gm = Tensor::empty(shape);
      const float* pg = gc.data();
      float* po = gm.data();
      for (size_t b = 0; b < factors.size(); ++b) {
        const Factors& f = factors[b];
        if (!f.finite) {
          std::fill(po + 9 * b, po + 9 * b + 9, std::nanf(""));
          continue;
        }
        Eigen::Matrix3d gr;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) gr(i, j) = double(pg[9 * b + 3 * i + j]);
        const Eigen::Matrix3d gt = f.u.transpose() * gr * f.v;
        const double floor = kMinGap * std::max(std::abs(f.s(0)), 1e-300);
        Eigen::Matrix3d gx = Eigen::Matrix3d::Zero();
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            if (i == j) continue;
            double d = f.s(i) + f.s(j);
            if (std::abs(d) < floor) d = d < 0 ? -floor : floor;
            gx(i, j) = (gt(i, j) - gt(j, i)) / d;
          }
        const Eigen::Matrix3d out = f.u * gx * f.v.transpose();
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) po[9 * b + 3 * i + j] = float(out(i, j));
      }
      grads.set(0, std::move(gm));
    });
  }
  return r;
}

}  // namespace host3r::nn
