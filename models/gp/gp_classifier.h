#pragma once
// Binary Gaussian-process classifier for grasp success (paper 003 §IV.B): ARD squared-
// exponential kernel, logistic likelihood, Laplace approximation (GPML Alg. 3.1 mode,
// Alg. 3.2 prediction, Alg. 5.1 marginal-likelihood gradient).
//
// Training: the hyperparameters theta = [log l_1..D, log sigma_f] maximize the approximate
// log marginal likelihood log q(y | X, theta) (paper 003 §V: "minimizing ... using conjugate
// gradients"; here L-BFGS-B from LBFGS++) from `restarts` seeded starts inside box bounds:
//   l_d     in [min_length_scale_factor, max_length_scale_factor] * sd_d(X)
//   sigma_f in [min_signal_sd, max_signal_sd]
// (the bounds keep separable data, whose likelihood grows without bound in sigma_f, finite).
// Starts: candidate 0 is l_d = sd_d(X), sigma_f = 2 (or the given initial kernel); then
// `screen_starts` random candidates perturb log l_d by U(-1.5, 1.5) and draw
// log sigma_f ~ U(log 0.5, log 10), all from one std::mt19937_64(seed). Candidate 0 always
// runs; the other `restarts - 1` L-BFGS-B runs start from the screened candidates with the
// highest log q (one Laplace mode each, no gradient). The best end point wins.
// Deviation for speed (documented): the search runs on a seeded random subset of at most
// `hyperopt_max_points` training points (0 = all); the final Laplace posterior always uses
// every point at the chosen hyperparameters. Each objective evaluation warm-starts Newton's
// iteration from the previous evaluation's a.
//
// Prediction (Alg. 3.2), batched over the m rows of X*: K* = K(X*, X) (m x n),
//   mean     f*  = K* grad log p(y | f-hat)
//   variance V*  = sigma_f^2 - colsum(V .* V),  V = L \ (W^1/2 K*^T)
//   P(y* = +1)   = integral sigma(f) N(f; f*, V*) df   (LogisticGaussianIntegral, not sigma(f*))
// On CPUs with AVX-512F, f* and V* come from PackedGpMoments (packed_gp_moments.h: the solve
// folded into a precomputed L^-1 W^1/2), which agrees with this Eigen form to rounding.
//
// Copyable value type.

#include <cstdint>
#include <functional>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/gp/ard_se_kernel.h"
#include "models/gp/laplace_posterior.h"
#include "models/gp/packed_gp_moments.h"

namespace graspd::models {

struct GpClassifierOptions {
  bool optimize_hyperparameters = true;
  int restarts = 3;
  int max_lbfgs_iterations = 60;
  double lbfgs_relative_tolerance = 1e-6;  ///< stop when -log q changes by less (relative)
  int screen_starts = 8;           ///< random candidates screened by log q (no gradient)
  int hyperopt_max_points = 300;   ///< subset size for the search (0 = all points)
  double min_length_scale_factor = 0.05;
  double max_length_scale_factor = 50.0;
  double min_signal_sd = 0.1;
  double max_signal_sd = 30.0;
  std::uint64_t seed = 1;
  LaplaceOptions laplace;
  /// Optional: called after each L-BFGS-B start with the fraction of starts done (< 1), and
  /// once with exactly 1 when Fit returns successfully. Does not affect the result.
  std::function<void(double fraction)> progress;

  absl::Status Validate() const;
};

struct GpPrediction {
  Eigen::VectorXd probability;      ///< P(y* = +1 | y) — P(success)
  Eigen::VectorXd latent_mean;      ///< f*
  Eigen::VectorXd latent_variance;  ///< V*
};

class GpClassifier {
 public:
  GpClassifier() = default;

  /// Fits hyperparameters (unless disabled) and the Laplace posterior.
  /// @param X inputs (n x D), @param y labels in {-1, +1}, both present.
  /// @param initial_kernel used as-is when !optimize_hyperparameters, else as start 0
  ///        (nullptr: the data-scaled default).
  static absl::StatusOr<GpClassifier> Fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                          const GpClassifierOptions& options = {},
                                          const ArdSeKernel* initial_kernel = nullptr);

  /// Rebuilds a fitted classifier from stored parameters (model files): training inputs,
  /// kernel, grad log p(y | f-hat), W^1/2 and the lower Cholesky factor L.
  static absl::StatusOr<GpClassifier> FromPosterior(const Eigen::MatrixXd& X, const ArdSeKernel& kernel,
                                                    const Eigen::VectorXd& grad_log_lik,
                                                    const Eigen::VectorXd& sqrt_w,
                                                    const Eigen::MatrixXd& L);

  /// How Predict computes f* and V*: kAuto = the AVX-512F kernel (packed_gp_moments.h) when
  /// the CPU has it, else Eigen; kPortable = always Eigen. Both agree to rounding.
  enum class Backend { kAuto, kPortable };

  /// Batched Alg. 3.2. @pre Xs.cols() == dimension().
  GpPrediction Predict(const Eigen::MatrixXd& Xs, Backend backend = Backend::kAuto) const;

  int dimension() const { return kernel_.dimension(); }
  const ArdSeKernel& kernel() const { return kernel_; }
  const Eigen::MatrixXd& training_inputs() const { return X_; }
  const LaplacePosterior& posterior() const { return posterior_; }
  double log_marginal_likelihood() const { return posterior_.log_marginal; }
  int optimizer_evaluations() const { return evaluations_; }

 private:
  void Pack();  // builds packed_ when the CPU supports it

  Eigen::MatrixXd X_;
  ArdSeKernel kernel_;
  LaplacePosterior posterior_;  // f, a, L, ... (f/a empty when built FromPosterior)
  PackedGpMoments packed_;      // empty without AVX-512F
  int evaluations_ = 0;
};

}  // namespace graspd::models
