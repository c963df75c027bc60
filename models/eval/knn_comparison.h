#pragma once
// LMNN k-NN versus Euclidean k-NN over repeated random splits (paper 002 §3.2, Fig. 4 and
// Fig. 7). Per split: a Standardizer is fitted on the training part (non-histogram columns
// only), LMNN learns the diagonal on the standardized training rows (seed = lmnn.seed + split
// index), and both k-NN classifiers (learned diagonal / all ones) label the test part.
// Reported: per-split accuracies, their mean and sd, the mean and sd of each feature's LMNN
// weight across splits (Fig. 7), and confusion matrices pooled over all test parts.

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "models/eval/confusion_matrix.h"
#include "models/eval/random_splits.h"
#include "models/metric/lmnn.h"

namespace graspd::models {

struct KnnComparisonOptions {
  SplitOptions splits;
  LmnnOptions lmnn;
  int k = 5;                         ///< k-NN neighbours (§3.2)
  std::vector<bool> histogram_mask;  ///< empty = no histogram columns
};

struct KnnComparison {
  std::vector<double> lmnn_accuracy;
  std::vector<double> euclidean_accuracy;
  double lmnn_mean = 0.0, lmnn_sd = 0.0;
  double euclidean_mean = 0.0, euclidean_sd = 0.0;
  Eigen::VectorXd weight_mean;  ///< per feature, over splits
  Eigen::VectorXd weight_sd;
  ConfusionMatrix lmnn_confusion;       ///< pooled over every split's test part
  ConfusionMatrix euclidean_confusion;  ///< same for Euclidean k-NN
};

absl::StatusOr<KnnComparison> CompareLmnnWithEuclideanKnn(const Eigen::MatrixXd& X,
                                                          const Eigen::VectorXi& labels,
                                                          const KnnComparisonOptions& options = {});

}  // namespace graspd::models
