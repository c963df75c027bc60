#pragma once
// k-nearest-neighbour classification in the learned LMNN metric: the task filter of paper 002
// §2 ("we apply k-Nearest Neighbor (k-NN) classification using the learned instances"; §3.2
// uses k = 5). Labels are arbitrary integers (binary success or several task classes).
//   vote_c(q) = (1/k) #{ neighbours of q with label c }
//   label(q)  = argmax_c vote_c(q); a tie goes to the tied class whose member is nearest to q.
// Batched: all queries' distances come from matrix products (MetricNeighbourIndex).
//
// Copyable value type.

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "models/metric/metric_neighbour_index.h"

namespace graspd::models {

struct KnnPrediction {
  Eigen::VectorXi labels;  ///< predicted label per query
  Eigen::MatrixXd votes;   ///< queries x classes(): fraction of the k neighbours per class
};

class KnnClassifier {
 public:
  KnnClassifier() = default;

  /// @param X standardized training rows, @param labels one per row,
  /// @param metric_diagonal LMNN diagonal (ones = Euclidean k-NN), @param k neighbours (>= 1).
  static absl::StatusOr<KnnClassifier> Create(const Eigen::MatrixXd& X,
                                              const Eigen::VectorXi& labels,
                                              const Eigen::VectorXd& metric_diagonal, int k = 5);

  /// @pre Q.cols() == dimension().
  KnnPrediction Predict(const Eigen::MatrixXd& Q) const;

  /// Votes from a neighbour table of this classifier's index (e.g. index().SearchWithSubset).
  /// The order of a row matters only to break a tie; see VoteIsOrderFree.
  KnnPrediction PredictFromNeighbours(const NeighbourTable& nb) const;

  /// True when no vote can tie (at most two classes and an odd number min(k, references) of
  /// neighbours): PredictFromNeighbours then gives the same result for a table in any order,
  /// e.g. from a search with NeighbourOrder::kSet.
  bool VoteIsOrderFree() const;

  /// Column of `votes` for `label`, or -1 if the label is not a training class.
  int ClassColumn(int label) const;

  const std::vector<int>& classes() const { return classes_; }  ///< ascending
  int k() const { return k_; }
  int dimension() const { return index_.dimension(); }
  const MetricNeighbourIndex& index() const { return index_; }
  const Eigen::VectorXi& labels() const { return labels_; }

 private:
  MetricNeighbourIndex index_;
  Eigen::VectorXi labels_;
  Eigen::VectorXi class_of_row_;  // column of `votes` for each training row
  std::vector<int> classes_;
  int k_ = 5;
};

}  // namespace graspd::models
