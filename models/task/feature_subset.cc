#include "models/task/feature_subset.h"

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace graspd::models {

absl::StatusOr<TrainedTaskModel> WithoutFeatureColumns(const TrainedTaskModel& model, const std::vector<int>& dropped) {
  const Eigen::Index D = model.metric_diagonal.size();
  if (model.kde_bandwidths.size() != D) {
    return absl::InvalidArgumentError(absl::StrCat("task '", model.task, "': ", model.kde_bandwidths.size(),
                                                   " KDE bandwidths for ", D, " metric weights"));
  }
  TrainedTaskModel out = model;
  for (int d : dropped) {
    if (d < 0 || d >= D) {
      return absl::InvalidArgumentError(
          absl::StrCat("task '", model.task, "': feature column ", d, " is outside [0, ", D, ")"));
    }
    out.metric_diagonal[d] = 0.0;
    out.kde_bandwidths[d] = 0.0;
  }
  if (!(out.metric_diagonal.array() > 0.0).any()) {
    return absl::InvalidArgumentError(absl::StrCat("task '", model.task, "': without the ", dropped.size(),
                                                   " dropped feature columns no column has a positive metric weight"));
  }
  return out;
}

}  // namespace graspd::models
