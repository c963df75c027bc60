#pragma once
// Per-grasp explanation of a task-aware score (issue 5): why a grasp ranked where it did.
//
// The k-NN filter and the KDE rank both look at the distance, in the learned LMNN metric, from
// the grasp's standardized features z to the task's demonstrations (paper 002 §2.1, Eq. 2):
//   D_M(z, x)^2 = sum_d m_d (z_d - x_d)^2,   M = diag(m).
// The explanation names the nearest *positive* demonstration x* (the one that dominates the
// KDE sum of Eq. 1 over positive demonstrations) and, per feature d, the contribution
//   c_d = m_d (z_d - x*_d)          (LMNN weight x standardized difference, signed)
// so that D_M(z, x*)^2 = sum_d c_d (z_d - x*_d). Features are listed by |c_d|, largest first:
// the relevant features on which the grasp still differs from the demonstration it resembles
// most; a heavily weighted feature with a small |c_d| is one on which it matches. A grasp ranks
// high when its distance to x* is small and the largest contributions are small.
//
// Transport-free; the server converts it to grasp.v1.GraspExplanation.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "models/task/task_predictor.h"

namespace graspd::models {

struct FeatureContribution {
  int feature = 0;                  ///< column index (model feature_names order)
  std::string name;                 ///< feature_names[feature]
  double weight = 0.0;              ///< m_d, LMNN diagonal
  double value = 0.0;               ///< z_d, the grasp's standardized feature
  double demonstration_value = 0.0; ///< x*_d
  double contribution = 0.0;        ///< c_d = m_d (z_d - x*_d)
};

struct GraspExplanation {
  int nearest_demonstration = -1;   ///< row of model.demonstrations (a positive one)
  double distance = 0.0;            ///< D_M(z, x*)
  std::vector<FeatureContribution> features;  ///< top_features entries by |c_d|, descending
};

/// Explains each row of `features` (raw, unstandardized; rows x feature_dimension()).
/// @param top_features how many contributions to list per row (capped at the number of features
///        with m_d > 0: a zero-weight feature never contributes and is never listed)
/// @return INVALID_ARGUMENT for a wrong column count, non-finite entries or top_features < 1.
absl::StatusOr<std::vector<GraspExplanation>> ExplainGrasps(const TaskPredictor& predictor,
                                                            const Eigen::MatrixXd& features, int top_features);

}  // namespace graspd::models
