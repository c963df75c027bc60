#include "models/eval/confusion_matrix.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace graspd::models {

double ConfusionMatrix::Accuracy() const {
  const int total = counts.sum();
  return total > 0 ? static_cast<double>(counts.trace()) / total : 0.0;
}

absl::StatusOr<ConfusionMatrix> ComputeConfusionMatrix(const Eigen::VectorXi& truth,
                                                       const Eigen::VectorXi& predicted) {
  if (truth.size() != predicted.size() || truth.size() == 0) {
    return absl::InvalidArgumentError(absl::StrCat("ComputeConfusionMatrix: ", truth.size(), " true and ",
                                                   predicted.size(), " predicted labels"));
  }
  ConfusionMatrix cm;
  cm.classes.assign(truth.data(), truth.data() + truth.size());
  cm.classes.insert(cm.classes.end(), predicted.data(), predicted.data() + predicted.size());
  std::sort(cm.classes.begin(), cm.classes.end());
  cm.classes.erase(std::unique(cm.classes.begin(), cm.classes.end()), cm.classes.end());
  const int C = static_cast<int>(cm.classes.size());
  auto column = [&](int label) {
    return static_cast<int>(std::lower_bound(cm.classes.begin(), cm.classes.end(), label) - cm.classes.begin());
  };
  cm.counts = Eigen::MatrixXi::Zero(C, C);
  for (int i = 0; i < truth.size(); ++i) ++cm.counts(column(truth[i]), column(predicted[i]));
  return cm;
}

absl::StatusOr<double> Accuracy(const Eigen::VectorXi& truth, const Eigen::VectorXi& predicted) {
  if (truth.size() != predicted.size() || truth.size() == 0) {
    return absl::InvalidArgumentError(absl::StrCat("Accuracy: ", truth.size(), " true and ",
                                                   predicted.size(), " predicted labels"));
  }
  return static_cast<double>((truth.array() == predicted.array()).count()) / truth.size();
}

}  // namespace graspd::models
