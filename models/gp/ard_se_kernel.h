#pragma once
// Automatic-relevance-determination squared-exponential covariance (paper 003 §IV.B):
//   k(x, x') = sigma_f^2 exp(-1/2 sum_d ((x_d - x'_d) / l_d)^2)
// Hyperparameters are handled in log space, theta = [log l_1, ..., log l_D, log sigma_f]
// (GPML's convention), with the derivative matrices (GPML §5.4.2)
//   dK/d log l_d   = K .* (x_id - x_jd)^2 / l_d^2
//   dK/d log sigma_f = 2 K.
//
// Copyable value type.

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace graspd::models {

class ArdSeKernel {
 public:
  ArdSeKernel() = default;

  /// @return INVALID_ARGUMENT unless every length scale and sigma_f is finite and > 0.
  static absl::StatusOr<ArdSeKernel> Create(const Eigen::VectorXd& length_scales, double signal_sd);
  /// theta = [log l_1..D, log sigma_f].
  static absl::StatusOr<ArdSeKernel> FromLogParameters(const Eigen::VectorXd& theta);

  Eigen::VectorXd LogParameters() const;
  int dimension() const { return static_cast<int>(length_scales_.size()); }
  int num_parameters() const { return dimension() + 1; }
  const Eigen::VectorXd& length_scales() const { return length_scales_; }
  double signal_sd() const { return signal_sd_; }
  double signal_variance() const { return signal_sd_ * signal_sd_; }  ///< k(x, x)

  /// K(X, X), exactly symmetric with diagonal sigma_f^2. Rows of X are points.
  Eigen::MatrixXd Gram(const Eigen::MatrixXd& X) const;
  /// Same as Gram, into *K (its storage is reused when the size matches).
  void GramInto(const Eigen::MatrixXd& X, Eigen::MatrixXd* K) const;
  /// K(A, B) (A.rows() x B.rows()).
  Eigen::MatrixXd Cross(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) const;
  /// dK/d theta_p for parameter p (0..D-1: log l_p, D: log sigma_f), given K = Gram(X).
  Eigen::MatrixXd GramDerivative(const Eigen::MatrixXd& X, const Eigen::MatrixXd& K, int p) const;

 private:
  Eigen::VectorXd length_scales_;
  double signal_sd_ = 1.0;
};

}  // namespace graspd::models
