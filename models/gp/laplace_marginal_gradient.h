#pragma once
// Gradient of the Laplace-approximate log marginal likelihood log q(y | X, theta) with respect
// to the log hyperparameters of the ARD squared-exponential kernel (GPML Alg. 5.1, Eq. 5.22-5.23):
//   R  = W^1/2 L^T \ (L \ W^1/2)                 (= W^1/2 B^-1 W^1/2)
//   s2 = d log q / d f-hat (Eq. 5.23), computed as 1/2 (1 - diag(B^-1)) .* (2 pi - 1), the
//        same quantity as Alg. 5.1's line with C = L \ (W^1/2 K) (derivation in the .cc)
//   for every theta_j, with C_j = dK/d theta_j:
//     s1 = 1/2 a^T C_j a - 1/2 tr(R C_j)        (explicit term)
//     b  = C_j grad log p(y | f-hat)
//     s3 = b - K R b                            (= d f-hat / d theta_j, Eq. 5.24)
//     d log q / d theta_j = s1 + s2^T s3         (+ implicit term through f-hat)
// Cost: one n^3 triangular solve and one triangular product, plus O(n^2) per hyperparameter.

#include <Eigen/Core>

#include "models/gp/ard_se_kernel.h"
#include "models/gp/laplace_posterior.h"

namespace graspd::models {

/// Reusable n x n buffers for repeated gradient evaluations (optional).
struct LaplaceGradientScratch {
  Eigen::MatrixXd Linv;
  Eigen::MatrixXd R;
};

/// @param X training inputs (n x D), @param K = kernel.Gram(X), @param post its Laplace mode.
/// @return d log q / d theta, theta = kernel.LogParameters().
Eigen::VectorXd LaplaceLogMarginalGradient(const ArdSeKernel& kernel, const Eigen::MatrixXd& X,
                                           const Eigen::MatrixXd& K, const LaplacePosterior& post,
                                           LaplaceGradientScratch* scratch = nullptr);

}  // namespace graspd::models
