#pragma once
// Batched prediction of one task model (DESIGN.md request path steps 6-8) over the rows of a
// feature matrix (candidates x D) and a metric matrix (candidates x metric_names):
//   z(q) = standardized features, clipped to +-3 sd (Standardizer::TransformClipped)
//   6. filter: k-NN vote in the LMNN metric (paper 002 §2.1, Eq. 2-3; k = knn_k)
//        vote(q)   = #{positive demonstrations among the k nearest of z(q)} / k
//        label(q)  = 1 iff k vote(q) >= knn_min_positive (the model's vote threshold, chosen
//                    by grouped CV); knn_min_positive = 0: the majority class
//                    (KnnClassifier's tie rule). accepted <=> label == 1
//   7. rank:   log p(z(q) | X_t), Eq. 1, over the kde_k nearest positive demonstrations
//   8. score:  P(success) = integral sigma(f) N(f; f*, V*) df on the PCA projection of the
//              t-test-selected metrics (paper 003 §IV.B, §V.C)
//      rank:   success_rank = rank_weights . ((q - rank_mean) / rank_scale) on the same rows
//              (models with a ranker; models/stats/pairwise_ranker.h)
// All candidates go through each stage as one batch (matrix products, no per-row loops over
// demonstrations).
//
// Create() validates the parameters and their mutual consistency (sizes, finiteness, labels,
// PCA orthonormality, and that the stored Laplace posterior is a mode of its own
// hyperparameters: f = K grad, grad = t - sigma(f), W^1/2 = sqrt(sigma(f)(1 - sigma(f))),
// diag(L L^T) = 1 + w .* diag(K)). A file that fails any of these is inconsistent and rejected.
//
// Copyable, immutable after Create; Predict is const and safe to call from many threads.

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "models/gp/gp_classifier.h"
#include "models/metric/kde_ranker.h"
#include "models/metric/knn_classifier.h"
#include "models/metric/standardizer.h"
#include "models/stats/pairwise_ranker.h"
#include "models/stats/pca.h"
#include "models/task/task_model.h"

namespace graspd::models {

struct PredictOptions {
  /// false: the GP scores only the rows the k-NN filter accepts (DESIGN.md: filter, then
  /// rank, then score); the other rows get NaN p_success / variance. true: every row.
  bool score_rejected = true;
  /// > 0: the GP scores at most this many of the rows it would score, those with the highest
  /// KDE log-likelihood (ties: lower row); the rest get NaN. The GP variance costs O(g^2) per
  /// row (g GP training points), so this bounds a request's GP time. 0 = no limit.
  int max_scored = 0;
};

/// Per-row results; every vector has one entry per input row.
struct TaskPredictionBatch {
  Eigen::VectorXi knn_label;           ///< 1 = accepted by the task filter, 0 = rejected
  Eigen::VectorXd knn_vote;            ///< fraction of the k neighbours that are positive
  Eigen::VectorXd kde_log_likelihood;  ///< log p(x* | X_t), Eq. 1
  bool has_gp = false;                 ///< false: the model has no GP or no metrics were given
  Eigen::VectorXd p_success;           ///< P(success) (NaN where not scored)
  Eigen::VectorXd latent_mean;         ///< f* (NaN where not scored)
  Eigen::VectorXd latent_variance;     ///< V* (NaN where not scored)
  /// Within-object ranking score (NaN where not scored or the model has no ranker); only
  /// differences between rows of one cloud mean anything.
  Eigen::VectorXd success_rank;
};

class TaskPredictor {
 public:
  TaskPredictor() = default;

  /// @return INVALID_ARGUMENT naming the first inconsistent field.
  static absl::StatusOr<TaskPredictor> Create(const TrainedTaskModel& model);

  /// @param features candidates x feature_dimension(), raw (unstandardized) feature rows
  /// @param metrics  candidates x metric_dimension(), raw metric rows; may be empty (0 rows or
  ///                 0 columns), then the GP stage is skipped (has_gp = false)
  /// @return INVALID_ARGUMENT for wrong column counts, row counts that differ, or non-finite
  ///         entries (naming row and column). Metric rows are read (and checked) only where
  ///         the GP scores (GpRows): the others may hold anything, e.g. NaN for metrics that
  ///         were never computed.
  absl::StatusOr<TaskPredictionBatch> Predict(const Eigen::MatrixXd& features,
                                              const Eigen::MatrixXd& metrics,
                                              const PredictOptions& options = {}) const;

  /// The rows whose metrics the GP stage reads, ascending, from a batch's filter and KDE
  /// results: the accepted rows (every row with score_rejected), cut to the max_scored with the
  /// highest KDE log-likelihood. Empty when the model has no GP. A caller can predict on
  /// features alone, compute metrics only for these rows, then predict again.
  std::vector<int> GpRows(const TaskPredictionBatch& filtered, const PredictOptions& options) const;

  int feature_dimension() const { return standardizer_.dimension(); }
  int metric_dimension() const { return static_cast<int>(model_.metric_names.size()); }
  bool has_gp() const { return model_.has_gp(); }
  bool has_ranker() const { return model_.has_ranker(); }
  const TrainedTaskModel& model() const { return model_; }

 private:
  TrainedTaskModel model_;
  Standardizer standardizer_;
  KnnClassifier knn_;
  KdeRanker kde_;
  Pca pca_;
  GpClassifier gp_;
  PairwiseRanker ranker_;  // weights empty without a ranker
  int positive_column_ = -1;     // column of knn_ votes for label 1
  double max_embedded_ = 0.0;    // bound on |embedded query value| (MaxEmbeddedMagnitude)
  std::vector<int> inactive_dimensions_;  // features with LMNN weight 0 (not embedded)
  std::vector<int> positive_rows_;  // demonstration rows with label 1 (= kde_ reference order)
};

/// Checks that every entry of `X` is finite; INVALID_ARGUMENT "<what> row r column c (name) is v".
absl::Status CheckFiniteRows(const Eigen::MatrixXd& X, const char* what,
                             const std::vector<std::string>& column_names = {});

}  // namespace graspd::models
