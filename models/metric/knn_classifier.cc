#include "models/metric/knn_classifier.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace graspd::models {

absl::StatusOr<KnnClassifier> KnnClassifier::Create(const Eigen::MatrixXd& X,
                                                    const Eigen::VectorXi& labels,
                                                    const Eigen::VectorXd& metric_diagonal, int k) {
  if (k < 1) return absl::InvalidArgumentError(absl::StrCat("KnnClassifier: k must be >= 1, got ", k));
  if (labels.size() != X.rows()) {
    return absl::InvalidArgumentError(absl::StrCat("KnnClassifier: ", X.rows(), " rows but ",
                                                   labels.size(), " labels"));
  }
  absl::StatusOr<MetricNeighbourIndex> index = MetricNeighbourIndex::Create(X, metric_diagonal);
  if (!index.ok()) return index.status();
  KnnClassifier c;
  c.index_ = *std::move(index);
  c.labels_ = labels;
  c.k_ = k;
  c.classes_.assign(labels.data(), labels.data() + labels.size());
  std::sort(c.classes_.begin(), c.classes_.end());
  c.classes_.erase(std::unique(c.classes_.begin(), c.classes_.end()), c.classes_.end());
  c.class_of_row_.resize(labels.size());
  for (int i = 0; i < labels.size(); ++i) c.class_of_row_[i] = c.ClassColumn(labels[i]);
  return c;
}

int KnnClassifier::ClassColumn(int label) const {
  auto it = std::lower_bound(classes_.begin(), classes_.end(), label);
  if (it == classes_.end() || *it != label) return -1;
  return static_cast<int>(it - classes_.begin());
}

bool KnnClassifier::VoteIsOrderFree() const {
  const int kk = std::min(k_, index_.size());
  return classes_.size() <= 2 && kk % 2 == 1;
}

KnnPrediction KnnClassifier::Predict(const Eigen::MatrixXd& Q) const {
  return PredictFromNeighbours(index_.Search(Q, k_));
}

KnnPrediction KnnClassifier::PredictFromNeighbours(const NeighbourTable& nb) const {
  const int m = static_cast<int>(nb.index.rows());
  const int C = static_cast<int>(classes_.size());
  const int kk = nb.k();
  KnnPrediction out;
  out.labels.resize(m);
  out.votes = Eigen::MatrixXd::Zero(m, C);
  std::vector<int> count(C);
  for (int q = 0; q < m; ++q) {
    std::fill(count.begin(), count.end(), 0);
    for (int c = 0; c < kk; ++c) ++count[class_of_row_[nb.index(q, c)]];
    // argmax count; neighbours are sorted by distance, so the first neighbour whose class
    // has the maximal count decides ties.
    const int best_count = *std::max_element(count.begin(), count.end());
    int best = -1;
    for (int c = 0; c < kk && best < 0; ++c) {
      const int cls = class_of_row_[nb.index(q, c)];
      if (count[cls] == best_count) best = cls;
    }
    for (int c = 0; c < C; ++c) out.votes(q, c) = static_cast<double>(count[c]) / kk;
    out.labels[q] = classes_[best];
  }
  return out;
}

}  // namespace graspd::models
