#pragma once
// The rotation group SO(3) in double precision: exponential and logarithm maps, hat/vee,
// geodesic distance, Jacobians, quaternions and uniform random rotations.
//
// Conventions (shared/design/ARCHITECTURE.md):
//  - Rotations are 3x3 orthonormal matrices with det +1 acting on column vectors.
//  - Tangent vectors are axis-angle vectors w = theta * axis (radians), R = exp(hat(w)).
//  - Quaternions are stored as (w, x, y, z): scalar part first. This is the one quaternion
//    order of the project; Eigen::Quaterniond's coeffs() order (x, y, z, w) is never exposed.
//  - Jacobians follow Sola et al., "A micro Lie theory for state estimation in robotics"
//    (arXiv:1812.01537): exp(w + dw) ~= exp(w) exp(Jr(w) dw) ~= exp(Jl(w) dw) exp(w).
#include "core/util/rng.h"

#include <Eigen/Core>

namespace host3r::core::so3 {

// Skew-symmetric matrix with hat(w) * v = w x v.
Eigen::Matrix3d hat(const Eigen::Vector3d& w);
// Inverse of hat; reads the skew part (W - W^T) / 2 so a slightly non-skew W is tolerated.
Eigen::Vector3d vee(const Eigen::Matrix3d& w_hat);

// Rodrigues' formula; Taylor-expanded below theta = 1e-4 (no 0/0), exact for any |w|.
Eigen::Matrix3d exp(const Eigen::Vector3d& w);
// Principal logarithm: |result| in [0, pi]. Stable near 0 (Taylor) and near pi (axis read
// from the symmetric part). R must be a rotation (orthonormality is not re-checked).
Eigen::Vector3d log(const Eigen::Matrix3d& r);

// Rotation angle of R in [0, pi], computed with atan2 (accurate at every angle).
double angle(const Eigen::Matrix3d& r);
// Geodesic (angular) distance between two rotations: angle(a^T b), radians in [0, pi].
double geodesic_distance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// Right and left Jacobians of exp and their inverses (see the header comment).
Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& w);
Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& w);
Eigen::Matrix3d right_jacobian_inverse(const Eigen::Vector3d& w);
Eigen::Matrix3d left_jacobian_inverse(const Eigen::Vector3d& w);

// Nearest rotation in the Frobenius norm (SVD with the determinant sign fixed).
Eigen::Matrix3d project_to_rotation(const Eigen::Matrix3d& m);
// True when |R^T R - I|_max <= tol and det(R) > 0.
bool is_rotation(const Eigen::Matrix3d& r, double tol = 1e-9);

// Quaternion (w, x, y, z) of R, with w >= 0 (Shepperd's method, stable for every R).
Eigen::Vector4d to_quaternion_wxyz(const Eigen::Matrix3d& r);
// Rotation of the quaternion (w, x, y, z); q is normalised first and must be non-zero.
Eigen::Matrix3d from_quaternion_wxyz(const Eigen::Vector4d& q);

// A rotation drawn uniformly (Haar measure) on SO(3): a normalised 4-D Gaussian quaternion.
Eigen::Matrix3d random_rotation(Rng& rng);
// exp(hat(sigma * n)) with n ~ N(0, I3): isotropic tangent-space noise of sigma radians per axis.
Eigen::Matrix3d random_perturbation(Rng& rng, double sigma);

}  // namespace host3r::core::so3
