#pragma once
// A task model restricted to the feature columns a query carries. A cloud without rgb has no
// intensity, image-gradient or colour evidence: those columns are all zeros ("no evidence",
// grasp/features/feature_layout.h), which the standardizer maps 3 sd below the mean of training
// data that always had colour, so they would dominate the k-NN distance of every candidate.
//
// The restriction drops the columns from the learned metric: m_d = 0 (paper 002 Eq. 2), the same
// state as a dimension LMNN switched off, so
//   * the k-NN filter measures D_M over the remaining columns only, and
//   * the KDE of Eq. 1, whose kernel Sigma = diag(h^2) is a product over dimensions, becomes its
//     marginal over the remaining columns (each factor integrates to 1 over a dropped one), over
//     the k nearest positive demonstrations in the restricted metric.
// Demonstrations, labels, standardization, bandwidths of the kept columns and the GP (which reads
// only the quality metrics) are unchanged.

#include <vector>

#include "absl/status/statusor.h"
#include "models/task/task_model.h"

namespace graspd::models {

/// `model` with metric weight and KDE bandwidth 0 on the `dropped` feature columns.
/// INVALID_ARGUMENT for a column outside [0, D), or when no column with a positive weight
/// would remain (the model then has nothing to compare).
absl::StatusOr<TrainedTaskModel> WithoutFeatureColumns(const TrainedTaskModel& model, const std::vector<int>& dropped);

}  // namespace graspd::models
