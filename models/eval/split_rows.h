#pragma once
// Row / column selection and summary statistics shared by the split-based evaluations
// (knn_comparison, heldout_evaluation). Index lists come from TrainTestSplit.

#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "models/eval/random_splits.h"

namespace graspd::models {

/// Rows `rows` of X, in the given order. @pre every index in [0, X.rows()).
Eigen::MatrixXd SelectRows(const Eigen::MatrixXd& X, const std::vector<int>& rows);
/// Entries `rows` of v, in the given order. @pre every index in [0, v.size()).
Eigen::VectorXi SelectEntries(const Eigen::VectorXi& v, const std::vector<int>& rows);
/// Columns `cols` of X, in the given order. @pre every index in [0, X.cols()).
Eigen::MatrixXd SelectColumns(const Eigen::MatrixXd& X, const std::vector<int>& cols);

struct MeanSd {
  double mean = 0.0;
  double sd = 0.0;  ///< sample standard deviation (n - 1); 0 for fewer than two values
};
/// Mean and sample sd of v (both 0 for an empty v).
MeanSd MeanAndSd(const std::vector<double>& v);

/// INVALID_ARGUMENT unless there is at least one split, each has non-empty train and test
/// parts, and every index is in [0, num_rows) (the message names split and index).
absl::Status ValidateSplits(const std::vector<TrainTestSplit>& splits, int num_rows);

}  // namespace graspd::models
