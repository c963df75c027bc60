#pragma once
// LMNN k-NN versus Euclidean k-NN over repeated random splits (paper 002 §3.2, Fig. 4 and
// Fig. 7). Per split: a Standardizer is fitted on the training part (non-histogram columns
// only), LMNN learns the diagonal on the standardized training rows (seed = lmnn.seed + split
// index), and both k-NN classifiers (learned diagonal / all ones) label the test part.
// Reported: per-split accuracies, their mean and sd, the mean and sd of each feature's LMNN
// weight across splits (Fig. 7), and confusion matrices pooled over all test parts.
// CompareLmnnWithEuclideanKnn draws the splits by row (RepeatedRandomSplits, as §3.2);
// CompareKnnOnSplits runs the same per-split procedure on given splits (e.g. held out by object
// instance, RepeatedGroupSplits in heldout_evaluation.h).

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
  int threads = 0;                   ///< splits fitted at once (0 = one per core); same result for any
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
  /// The split's LMNN diagonal shrunk toward Euclidean, ShrinkTowardEuclidean(m, X_train,
  /// shrinkage) (lmnn.h; our addition — the trainer picks the shrinkage by object-grouped CV);
  /// equal to lmnn_* when shrinkage = 0.
  double shrinkage = 0.0;
  std::vector<double> shrunk_accuracy;
  double shrunk_mean = 0.0, shrunk_sd = 0.0;
};

/// Random 70/30 splits by row (options.splits), then CompareKnnOnSplits.
/// @return INVALID_ARGUMENT for size mismatch or bad split options; LMNN / k-NN errors as is.
absl::StatusOr<KnnComparison> CompareLmnnWithEuclideanKnn(const Eigen::MatrixXd& X,
                                                          const Eigen::VectorXi& labels,
                                                          const KnnComparisonOptions& options = {});

/// The per-split procedure above on given splits; split s fits LMNN with seed lmnn.seed + s.
/// @param X raw feature rows (n x D), @param labels n class labels,
/// @param histogram_mask empty or D flags (true = not standardized),
/// @param shrinkage lambda in [0, 1] of the shrunk arm (KnnComparison::shrunk_*).
/// @param lmnn_groups empty (the paper's LMNN) or n group ids: each split's LMNN pairs
///        training rows of different groups only (cross-group LMNN, lmnn.h).
/// @param threads splits fitted at once, 0 = one per core. The result does not depend on it
///        (split s is the same fit on any thread). With more than one thread, lmnn.progress is
///        called once per split, with 1, when the split is done, never concurrently.
/// @return INVALID_ARGUMENT for size mismatch, no splits, an empty part, an index outside
///         [0, n) or threads < 0; LMNN / k-NN errors as is (the lowest failing split's).
absl::StatusOr<KnnComparison> CompareKnnOnSplits(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                                 const std::vector<TrainTestSplit>& splits,
                                                 const LmnnOptions& lmnn, int k,
                                                 const std::vector<bool>& histogram_mask, double shrinkage = 0.0,
                                                 const Eigen::VectorXi& lmnn_groups = Eigen::VectorXi(),
                                                 int threads = 0);

}  // namespace graspd::models
