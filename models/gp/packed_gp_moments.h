#pragma once
// AVX-512F form of the Laplace GP classifier's batched predictive moments (Rasmussen &
// Williams, GPML Alg. 3.2 lines 4-6; paper 003 §IV.B), for the ARD squared-exponential kernel:
//   k*_i = k(x_i, x*)                               (n training points)
//   f*   = k*^T grad log p(y | f-hat)               (Alg. 3.2 line 4)
//   v    = L \ (W^1/2 k*)                           (line 5)
//   V*   = k(x*, x*) - v^T v                        (line 6)
// GpClassifier::Predict uses it when the CPU has AVX-512F; the portable path (Eigen: K(X, X*),
// one triangular solve for all candidates) gives the same moments to rounding (tested).
//
// What differs from the portable path:
//  - The solve is folded into a precomputed lower-triangular M = L^-1 diag(W^1/2), so
//    v = M k* is a triangular matrix product without a dependency chain. The explicit inverse
//    is well conditioned here: B = L L^T = I + W^1/2 K W^1/2 has every eigenvalue >= 1, so
//    |L^-1|_2 <= 1 and cond(L) = cond(B)^1/2 <= (1 + n sigma_f^2 / 4)^1/2 (W <= 1/4).
//  - k*, f* and |M k*|^2 are computed for 24 candidates at a time while their kernel columns
//    stay in cache: no n x m intermediate matrix.
//  - exp() is a vectorized Cody–Waite reduction plus a degree-13 Taylor polynomial (truncation
//    < 5e-18 relative on |r| <= ln2 / 2); arguments below -708 give 0 instead of a subnormal
//    (an absolute error below 1e-307 against sigma_f^2).
// Why: the portable solve runs in Eigen's baseline-x86-64 (SSE2) kernels and was ~60 % of a
// task prediction's GP time (bench/README.md, "Task models").
//
// Copyable value type; const methods may run concurrently.

#include <vector>

#include <Eigen/Core>

#include "models/gp/ard_se_kernel.h"

namespace graspd::models {

class PackedGpMoments {
 public:
  PackedGpMoments() = default;

  /// The CPU has AVX-512F (checked once).
  static bool CpuSupported();

  /// Precomputes M (O(n^3 / 3), once at fit or load). @pre CpuSupported(); X is n x D,
  /// grad_log_lik and sqrt_w have n entries, L is n x n (only its lower triangle is read).
  PackedGpMoments(const Eigen::MatrixXd& X, const ArdSeKernel& kernel, const Eigen::VectorXd& grad_log_lik,
                  const Eigen::VectorXd& sqrt_w, const Eigen::MatrixXd& L);

  bool empty() const { return n_ == 0; }

  /// f* and V* (clamped to >= 0) for every row of Xs (m x D). @pre !empty(), Xs.cols() == D.
  void Compute(const Eigen::MatrixXd& Xs, Eigen::VectorXd* mean, Eigen::VectorXd* variance) const;

 private:
  int n_ = 0, dim_ = 0;
  double signal_variance_ = 0.0;
  Eigen::VectorXd inv_length_scales_;
  std::vector<double> scaled_inputs_;  // S = X diag(1/l), row-major n x D
  std::vector<double> grad_log_lik_;   // n
  std::vector<double> m_panels_;       // M in panels of rows (gp_moments_internal.h)
};

}  // namespace graspd::models
