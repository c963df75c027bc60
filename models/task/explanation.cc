#include "models/task/explanation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "models/metric/standardizer.h"

namespace graspd::models {

absl::StatusOr<std::vector<GraspExplanation>> ExplainGrasps(const TaskPredictor& predictor,
                                                            const Eigen::MatrixXd& features, int top_features) {
  const TrainedTaskModel& model = predictor.model();
  const int D = predictor.feature_dimension();
  if (top_features < 1) {
    return absl::InvalidArgumentError(absl::StrCat("explanation: top_features must be >= 1, got ", top_features));
  }
  if (features.rows() > 0 && features.cols() != D) {
    return absl::InvalidArgumentError(absl::StrCat("explanation: features have ", features.cols(),
                                                   " columns, the model uses ", D));
  }
  if (absl::Status s = CheckFiniteRows(features, "features", model.feature_names); !s.ok()) return s;
  absl::StatusOr<Standardizer> standardizer =
      Standardizer::FromParameters(model.feature_mean, model.feature_sd, model.histogram_mask);
  if (!standardizer.ok()) return standardizer.status();
  const Eigen::MatrixXd Z = standardizer->TransformClipped(features);
  const Eigen::ArrayXd m = model.metric_diagonal.array();
  // Features the metric ignores (m_d = 0: LMNN zeroed them, or the colourless variant of
  // feature_subset.h dropped them) contribute 0 whatever the grasp: never listed.
  const int used = static_cast<int>((m > 0.0).count());
  const int top = std::min(top_features, used);

  std::vector<GraspExplanation> out(static_cast<std::size_t>(features.rows()));
  std::vector<int> order(static_cast<std::size_t>(D));
  for (Eigen::Index r = 0; r < Z.rows(); ++r) {
    // Nearest positive demonstration in D_M (Eq. 2); ties: the lower row. The request path
    // explains only the returned grasps (tens), so a direct scan is cheap.
    GraspExplanation& e = out[static_cast<std::size_t>(r)];
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < model.demonstrations.rows(); ++i) {
      if (model.demonstration_labels[i] != 1) continue;
      const double d2 = (m * (Z.row(r) - model.demonstrations.row(i)).array().transpose().square()).sum();
      if (d2 < best) {
        best = d2;
        e.nearest_demonstration = static_cast<int>(i);
      }
    }
    e.distance = std::sqrt(best);
    const Eigen::RowVectorXd x = model.demonstrations.row(e.nearest_demonstration);
    Eigen::ArrayXd c = m * (Z.row(r) - x).array().transpose();
    std::iota(order.begin(), order.end(), 0);
    // By |c_d|, largest first; among equal contributions, features the metric uses first.
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      if (std::abs(c[a]) != std::abs(c[b])) return std::abs(c[a]) > std::abs(c[b]);
      return (m[a] > 0.0) > (m[b] > 0.0);
    });
    e.features.reserve(static_cast<std::size_t>(top));
    for (int j = 0; j < top; ++j) {
      const int d = order[static_cast<std::size_t>(j)];
      FeatureContribution f;
      f.feature = d;
      f.name = d < static_cast<int>(model.feature_names.size()) ? model.feature_names[d] : absl::StrCat("feature_", d);
      f.weight = m[d];
      f.value = Z(r, d);
      f.demonstration_value = x[d];
      f.contribution = c[d];
      e.features.push_back(std::move(f));
    }
  }
  return out;
}

}  // namespace graspd::models
