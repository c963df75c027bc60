#pragma once
// ROC curve and area under it for training reports (paper 003 §III.C: "a classifier's
// predictions are used to create a Receiver Operating Curve (ROC) ... The area under the curve
// (AUC)"). A label > 0 is positive (so {0, 1} and {-1, +1} both work); a higher score means
// "more positive".
// The curve has one point per distinct score threshold (descending), from (0, 0) to (1, 1):
// a group of tied scores moves FPR and TPR together, so the trapezoid under the curve equals the
// Mann–Whitney statistic with ties counted 1/2:
//   AUC = (R_pos - n_pos (n_pos + 1) / 2) / (n_pos n_neg),  R_pos = sum of mid-ranks of positives.

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace graspd::models {

struct RocPoint {
  double threshold = 0.0;  ///< predict positive when score >= threshold (+inf for (0, 0))
  double false_positive_rate = 0.0;
  double true_positive_rate = 0.0;
};

/// @return INVALID_ARGUMENT for size mismatch, non-finite scores or a missing class.
absl::StatusOr<std::vector<RocPoint>> RocCurve(const Eigen::VectorXd& scores, const Eigen::VectorXi& labels);

/// Trapezoid area under the curve points.
double AreaUnderCurve(const std::vector<RocPoint>& curve);

/// Mann–Whitney AUC with mid-ranks (independent of the curve code).
absl::StatusOr<double> MannWhitneyAuc(const Eigen::VectorXd& scores, const Eigen::VectorXi& labels);

/// Stratified AUC: the Mann–Whitney statistic over (positive, negative) pairs of the same
/// stratum only, pooled: sum_s AUC_s n+_s n-_s / sum_s n+_s n-_s (a stratum without both
/// classes adds nothing). The chance that, of a positive and a negative in one stratum (one
/// object), the positive scores higher, ties half: a ranking within each object, without the
/// pooled AUC's credit for telling objects apart. INVALID_ARGUMENT for mismatched sizes,
/// non-finite scores, or no stratum with both classes.
absl::StatusOr<double> StratifiedMannWhitneyAuc(const Eigen::VectorXd& scores, const Eigen::VectorXi& labels,
                                                const std::vector<int>& strata);

}  // namespace graspd::models
