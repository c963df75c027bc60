#pragma once
// Seeded synthetic task-training sets for the trainer / predictor / model-file tests
// (header-only; also used by tests/server/model_repository_test.cc).
//
// Features (D = 16): columns 0 and 3 carry the task label (+-shift + N(0, 1)), columns 1, 2,
// 4..9 are N(0, 1) noise with varied scales, columns 10..15 are a 6-bin count-normalized
// histogram (histogram_mask true) that does not depend on the label.
// Metrics (M = 6): success = [m_1 + 0.8 m_4 + 0.3 N(0, 1) > 0]; the other columns are noise
// (column 0 at a large scale, so unstandardized PCA would be fooled by it).

#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "models/task/trainer.h"

namespace graspd::models::testing {

inline TrainingSet MakeTaskTrainingSet(int n, std::uint64_t seed, double shift = 1.2) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  constexpr int D = 16, M = 6;
  TrainingSet data;
  data.features.resize(n, D);
  data.task_labels.resize(n);
  data.metrics.resize(n, M);
  data.success_labels.resize(n);
  for (int i = 0; i < n; ++i) {
    const int label = i % 2;
    data.task_labels[i] = label;
    for (int d = 0; d < 10; ++d) data.features(i, d) = (1.0 + 0.5 * d) * normal(rng);
    data.features(i, 0) += label ? shift : -shift;
    data.features(i, 3) += (label ? shift : -shift) * 2.5;  // column 3 has sd 2.5
    double total = 0.0;
    for (int b = 0; b < 6; ++b) total += (data.features(i, 10 + b) = uniform(rng) + 0.01);
    for (int b = 0; b < 6; ++b) data.features(i, 10 + b) /= total;
    for (int j = 0; j < M; ++j) data.metrics(i, j) = normal(rng);
    data.metrics(i, 0) *= 50.0;
    const double s = data.metrics(i, 1) + 0.8 * data.metrics(i, 4) + 0.3 * normal(rng);
    data.success_labels[i] = s > 0.0 ? 1 : 0;
  }
  for (int d = 0; d < D; ++d) {
    data.feature_names.push_back(d < 10 ? "f" + std::to_string(d) : "hist" + std::to_string(d - 10));
    data.histogram_mask.push_back(d >= 10);
  }
  for (int j = 0; j < M; ++j) data.metric_names.push_back("m" + std::to_string(j));
  return data;
}

/// Small, fast options (a few splits, two GP starts).
inline TrainOptions FastTrainOptions(const std::string& task = "pouring") {
  TrainOptions o;
  o.task = task;
  o.gripper = "parallel_jaw_85";
  o.seed = 7;
  o.evaluation_splits = 4;
  o.gp_evaluation_splits = 2;
  o.gp.restarts = 2;
  o.gp.screen_starts = 4;
  o.gp.max_lbfgs_iterations = 30;
  o.created_time = "2024-01-01T00:00:00Z";
  return o;
}

}  // namespace graspd::models::testing
