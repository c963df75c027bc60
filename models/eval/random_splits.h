#pragma once
// Repeated random train/test splits for evaluation (paper 002 §3.2: "we run the LMNN and k-NN
// a 100 times, using random splits of the collected data with a ratio of 70% training and 30%
// test data. We also make sure that each split contains at least 25% positive and negative
// examples").
// Each split is a uniform random permutation cut at round(train_fraction * n); it is redrawn
// until every class makes up >= min_class_fraction of both the training and the test part
// (rejection sampling, up to max_attempts). If no draw qualifies, that split is drawn stratified
// (every class cut at the same fraction), which is the closest achievable. All draws come from
// one std::mt19937_64(seed).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace graspd::models {

struct SplitOptions {
  int num_splits = 100;
  double train_fraction = 0.7;
  double min_class_fraction = 0.25;  ///< per class, in train and in test (0 disables)
  int max_attempts = 1000;
  std::uint64_t seed = 1;

  absl::Status Validate() const;
};

struct TrainTestSplit {
  std::vector<int> train;  ///< row indices, ascending
  std::vector<int> test;   ///< row indices, ascending
};

/// @return INVALID_ARGUMENT for bad options, fewer than 2 rows, or a class whose overall
///         fraction is below min_class_fraction (no split could satisfy it).
absl::StatusOr<std::vector<TrainTestSplit>> RepeatedRandomSplits(const Eigen::VectorXi& labels,
                                                                 const SplitOptions& options = {});

}  // namespace graspd::models
