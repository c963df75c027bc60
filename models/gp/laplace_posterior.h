#pragma once
// Laplace approximation for binary GP classification with the logistic likelihood
// (paper 003 §IV.B: "Laplace's method is employed ... a Gaussian approximation q(f | y)";
// Rasmussen & Williams, GPML, Alg. 3.1 and Eq. 3.32).
//
// Labels y_i in {-1, +1}, t_i = (y_i + 1) / 2, pi_i = sigma(f_i):
//   log p(y | f)         = sum_i log sigma(y_i f_i)
//   grad log p(y | f)    = t - pi
//   W = -grad^2 log p    = diag(pi (1 - pi))
//   grad^3 log p (diag)  = -pi (1 - pi) (1 - 2 pi)
// Mode finding (Alg. 3.1), in the numerically stable form with B = I + W^1/2 K W^1/2:
//   b = W f + grad log p(y | f)
//   L = chol(B)
//   a = b - W^1/2 L^T \ (L \ (W^1/2 K b))
//   f = K a
// with step halving on a (a <- (a_old + a) / 2) while Psi(f) = -a^T f / 2 + log p(y | f)
// does not increase (the robustness the GPML code adds to Alg. 3.1). Converged when
// |grad log p(y | f) - a|_inf <= tolerance, i.e. f = K grad log p(y | f) (the mode condition).
// Approximate log marginal likelihood (Eq. 3.32 via Alg. 3.1's last line):
//   log q(y | X, theta) = -a^T f / 2 + log p(y | f) - sum_i log L_ii.
//
// Copyable value type (holds the n x n Cholesky factor).

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace graspd::models {

struct LaplaceOptions {
  int max_newton_iterations = 100;
  double tolerance = 1e-11;  ///< on |grad log p(y | f) - a|_inf
  int max_halvings = 30;

  absl::Status Validate() const;
};

struct LaplacePosterior {
  Eigen::VectorXd f;             ///< mode f-hat
  Eigen::VectorXd a;             ///< K^-1 f-hat (Newton's a)
  Eigen::VectorXd grad_log_lik;  ///< grad log p(y | f-hat) (= a at the mode)
  Eigen::VectorXd sqrt_w;        ///< W^1/2 at f-hat
  Eigen::MatrixXd L;             ///< lower Cholesky factor of B = I + W^1/2 K W^1/2 at f-hat
  double log_lik = 0.0;          ///< log p(y | f-hat)
  double log_marginal = 0.0;     ///< log q(y | X, theta)
  int newton_iterations = 0;
  bool converged = false;
};

/// Alg. 3.1 on the n x n prior covariance K and labels y in {-1, +1}.
/// @param warm_start_a optional a from a previous fit (e.g. previous hyperparameters); used
///        when it gives a higher Psi than the zero start (as the GPML code does).
/// @return INVALID_ARGUMENT on size/label/finiteness errors; INTERNAL if B is not positive
///         definite numerically (cannot happen for a PSD K).
absl::StatusOr<LaplacePosterior> FindLaplaceMode(const Eigen::MatrixXd& K, const Eigen::VectorXd& y,
                                                 const LaplaceOptions& options = {},
                                                 const Eigen::VectorXd* warm_start_a = nullptr);

/// Same as FindLaplaceMode, writing into *out and reusing its buffers (out->L's storage holds
/// B during the iteration). `warm_start_a` may point to out->a.
absl::Status FindLaplaceModeInPlace(const Eigen::MatrixXd& K, const Eigen::VectorXd& y,
                                    const LaplaceOptions& options, const Eigen::VectorXd* warm_start_a,
                                    LaplacePosterior* out);

/// log sigma(z), stable for large |z|.
double LogSigmoid(double z);

}  // namespace graspd::models
