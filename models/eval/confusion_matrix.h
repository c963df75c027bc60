#pragma once
// Confusion matrix and accuracy for training reports (binary or multi-class integer labels).
//   counts(r, c) = #{ i : truth_i = classes[r], predicted_i = classes[c] }
//   accuracy     = trace(counts) / n

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace graspd::models {

struct ConfusionMatrix {
  std::vector<int> classes;  ///< ascending union of the true and predicted labels
  Eigen::MatrixXi counts;    ///< rows: true class, columns: predicted class

  double Accuracy() const;
};

/// @return INVALID_ARGUMENT if the sizes differ or are 0.
absl::StatusOr<ConfusionMatrix> ComputeConfusionMatrix(const Eigen::VectorXi& truth,
                                                       const Eigen::VectorXi& predicted);

/// Fraction of equal entries; INVALID_ARGUMENT if the sizes differ or are 0.
absl::StatusOr<double> Accuracy(const Eigen::VectorXi& truth, const Eigen::VectorXi& predicted);

}  // namespace graspd::models
