#pragma once
// Welch's two-sample t-test per metric and the selection of the metrics that best separate the
// classes (paper 003 §V.C: "t-test is applied on each metrics separately ... Three metrics with
// the smallest p-value are selected as the input of GP").
//   t  = (mean_a - mean_b) / sqrt(s_a^2 / n_a + s_b^2 / n_b)        (sample variances, n - 1)
//   df = (s_a^2/n_a + s_b^2/n_b)^2 / ((s_a^2/n_a)^2/(n_a - 1) + (s_b^2/n_b)^2/(n_b - 1))
//   p  = P(|T_df| >= |t|)                                           (two-sided)
// Degenerate case (both groups constant): the standard error is 0; then t = 0, p = 1 if the
// means are equal, t = +-inf, p = 0 otherwise, and df = n_a + n_b - 2.

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace graspd::models {

struct WelchTTestResult {
  double t = 0.0;
  double df = 0.0;
  double p_value = 1.0;
  double mean_a = 0.0, mean_b = 0.0;
  double variance_a = 0.0, variance_b = 0.0;  ///< sample variances (n - 1)
};

/// @return INVALID_ARGUMENT unless both samples have >= 2 finite values.
absl::StatusOr<WelchTTestResult> WelchTTest(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

/// One test per column of X, group a = rows with positive label (> 0), b = the others.
absl::StatusOr<std::vector<WelchTTestResult>> WelchTTestPerColumn(const Eigen::MatrixXd& X,
                                                                  const Eigen::VectorXi& labels);

/// Indices of the `m` smallest p-values (ties: lower index first), in increasing p order.
/// m is clamped to [0, p.size()].
std::vector<int> SelectSmallestP(const std::vector<WelchTTestResult>& tests, int m);

}  // namespace graspd::models
