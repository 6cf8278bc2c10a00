#pragma once
// Rotation averaging: absolute rotations R_i = world_from_cam_i from relative measurements
// R_ij = cam_i_from_cam_j (so R_j = R_i R_ij), weights kappa_ij > 0.
//
// Shonan averaging (Dellaert, Rosen, Wu, Mahony, Carlone, "Shonan Rotation Averaging: Global
// Optimality by Surfing SO(p)^n", ECCV 2020; facts in shared/spec/pose-averaging.md):
//   min over Y_i in St(3, p) (Y_i = Q_i P, Q_i in SO(p), P = [I3; 0]) of
//     f(Y) = sum kappa_ij |Y_j - Y_i R_ij|_F^2 = tr(Y L Y^T),
//   L the 3N x 3N connection Laplacian (diagonal blocks (sum of incident kappa) I3,
//   off-diagonal blocks -kappa R_ij and -kappa R_ij^T).
//   Each level p of the Riemannian staircase is solved by a Riemannian trust-region method with
//   truncated CG (exact Riemannian Hessian V -> Proj(2 V (L - Lambda)); polar retraction).
//   This optimises the same cost over the same manifold as the paper's LM on SO(p) with
//   Q <- Q exp(sum delta_k E_k): only the 3p - 6 generators that move Q P matter.
//   Certificate: Lambda = blockdiag(sym((Y L)_i^T Y_i)), A = L - Lambda; Y is globally optimal
//   when lambda_min(A) >= -certificate_tol. lambda_min: dense eigen-solver for 3N <=
//   dense_eigen_max, else Lanczos (Spectra) on the shifted operator lambda_max I - A.
//   Not certified: lift to p + 1 along the eigenvector of lambda_min (a second-order descent
//   direction) with a backtracking line search, and optimise again.
//   Rounding: top-3 singular subspace of Y (3 x 3N), global reflection fixed by the majority
//   of block determinants, each block projected to SO(3); the gauge is fixed by R_0 = I.
// Initialisers: chordal relaxation (linear least squares of sum kappa |R_j - R_i R_ij|^2 with
// R_0 = I, sparse LDL^T, then SVD projection of each block), maximum-weight spanning tree, and
// the spanning tree of cycle-consistent edges (triangle votes) that survives corrupted edges.
// Robust option: IRLS with Huber or Geman-McClure weights on the geodesic edge residuals,
// re-solving the chordal problem with an annealed scale; the final weights then feed one
// certified Shonan solve (the certificate is for the reweighted problem).
#include "infer/robust_kernel.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace host3r::infer {

struct RotationEdge {
  int i = 0;
  int j = 0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // R_ij = cam_i_from_cam_j
  double weight = 1.0;                                     // kappa_ij > 0
};

// kConsistentTree: the maximum spanning tree of edges scored by how many triangles (i, j, k)
// close within triangle_threshold_deg (R_ij R_jk R_ik^T ~ I) -- a cycle-consistency vote that
// keeps corrupted edges out of the tree -- composed from frame 0. The robust default.
enum class RotationInit { kChordal, kSpanningTree, kConsistentTree };

struct ShonanOptions {
  int p_min = 3;
  int p_max = 10;                  // the reference library's limit
  double certificate_tol = 1e-4;   // certified when lambda_min(A) >= -certificate_tol
  int max_iterations = 300;        // trust-region iterations per level
  int max_inner_iterations = 500;  // truncated-CG iterations per trust-region step
  double gradient_tol = 1e-10;     // |Riemannian gradient| (weights normalised to mean 1) per sqrt(N)
  int dense_eigen_max = 900;       // 3N up to this: dense eigen-solver for lambda_min
  void check() const;
};

struct ShonanLevel {
  int p = 0;
  double cost = 0.0;
  double gradient_norm = 0.0;
  double lambda_min = 0.0;
  int iterations = 0;
};

struct ShonanResult {
  std::vector<Eigen::Matrix3d> rotations;  // world_from_cam_i rotation, rotations[0] = I
  bool certified = false;
  double lambda_min = 0.0;     // of the last level's certificate matrix (weights normalised to mean 1)
  int p = 0;                   // level of the returned solution
  double cost = 0.0;           // sum kappa |R_j - R_i R_ij|^2 of the rounded rotations (original weights)
  double relaxed_cost = 0.0;   // f(Y) at the last level (original weights); <= cost; equal when tight
  std::vector<ShonanLevel> levels;
};

// Shonan averaging from initial rotations (num_frames of them). The graph must be connected.
ShonanResult shonan_averaging(int num_frames, const std::vector<RotationEdge>& edges,
                              const std::vector<Eigen::Matrix3d>& initial,
                              const ShonanOptions& options = {});

// lambda_min of the certificate matrix A = L - Lambda(Y) for a p x 3N Y (rows p >= 3).
double certificate_lambda_min(int num_frames, const std::vector<RotationEdge>& edges,
                              const Eigen::MatrixXd& y, int dense_eigen_max = 900,
                              Eigen::VectorXd* eigenvector = nullptr);

// Initialisers (rotations[0] = I).
std::vector<Eigen::Matrix3d> chordal_rotations(int num_frames, const std::vector<RotationEdge>& edges);
std::vector<Eigen::Matrix3d> spanning_tree_rotations(int num_frames, const std::vector<RotationEdge>& edges);
// Spanning tree on cycle-consistency votes; at most max_triangles third frames are tried per edge.
std::vector<Eigen::Matrix3d> consistent_tree_rotations(int num_frames, const std::vector<RotationEdge>& edges,
                                                       double triangle_threshold_deg = 10.0,
                                                       int max_triangles = 50);

// sum kappa |R_j - R_i R_ij|_F^2 and the per-edge geodesic residuals angle(R_j^T R_i R_ij).
double rotation_cost(const std::vector<RotationEdge>& edges, const std::vector<Eigen::Matrix3d>& rotations);
std::vector<double> rotation_residuals(const std::vector<RotationEdge>& edges,
                                       const std::vector<Eigen::Matrix3d>& rotations);

struct RotationAveragingOptions {
  RotationInit init = RotationInit::kConsistentTree;
  double triangle_threshold_deg = 10.0;  // kConsistentTree
  int max_triangles = 50;                // kConsistentTree
  bool shonan = true;                    // false: stop after the initialiser (+ IRLS)
  RobustKernel robust = RobustKernel::kNone;
  double robust_scale_deg = 5.0;         // final kernel scale c
  double robust_start_deg = 60.0;        // annealing starts here and halves down to c
  int irls_iterations = 30;
  ShonanOptions shonan_options;
  void check() const;
};

struct RotationAveragingResult {
  std::vector<Eigen::Matrix3d> rotations;  // world_from_cam_i rotation, rotations[0] = I
  std::vector<double> edge_weights;        // the weights of the final solve (IRLS-reweighted)
  std::vector<double> residual_deg;        // per edge, of the returned rotations
  int irls_iterations = 0;
  bool shonan_run = false;
  ShonanResult shonan;                     // when shonan_run
};

RotationAveragingResult average_rotations(int num_frames, const std::vector<RotationEdge>& edges,
                                          const RotationAveragingOptions& options = {});

}  // namespace host3r::infer
