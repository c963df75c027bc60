// WithoutFeatureColumns: the restricted model ignores the dropped columns of a query, and its
// k-NN vote and KDE are paper 002's Eq. 2 and Eq. 1 evaluated directly over the kept columns.

#include "models/task/feature_subset.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "models/task/task_predictor.h"
#include "models/task/trainer.h"
#include "tests/models/task_data.h"

namespace graspd::models {
namespace {

using testing::FastTrainOptions;
using testing::MakeTaskTrainingSet;

// Column 3 carries the label; 10..15 are the label-free histogram (like the rgb groups).
const std::vector<int> kDropped = {3, 10, 11, 12, 13, 14, 15};

TEST(FeatureSubsetTest, RestrictedModelIgnoresDroppedColumnsAndMatchesEq1AndEq2OverTheRest) {
  auto trained = Train(MakeTaskTrainingSet(160, 11), FastTrainOptions());
  ASSERT_TRUE(trained.ok()) << trained.status();
  const TrainedTaskModel& full_model = trained->model;
  auto restricted_model = WithoutFeatureColumns(full_model, kDropped);
  ASSERT_TRUE(restricted_model.ok()) << restricted_model.status();
  const TrainedTaskModel& m = *restricted_model;
  for (int d : kDropped) EXPECT_EQ(m.metric_diagonal[d], 0.0) << d;
  EXPECT_EQ(m.metric_diagonal[0], full_model.metric_diagonal[0]);
  EXPECT_EQ(m.demonstrations, full_model.demonstrations);

  auto full = TaskPredictor::Create(full_model);
  auto restricted = TaskPredictor::Create(m);
  ASSERT_TRUE(full.ok() && restricted.ok());
  const TrainingSet queries = MakeTaskTrainingSet(30, 77);
  Eigen::MatrixXd moved = queries.features;  // the dropped columns at other values
  for (int d : kDropped) moved.col(d).setConstant(d == 3 ? 2.5 : 0.0);

  auto a = restricted->Predict(queries.features, queries.metrics);
  auto b = restricted->Predict(moved, queries.metrics);
  auto fa = full->Predict(queries.features, queries.metrics);
  auto fb = full->Predict(moved, queries.metrics);
  ASSERT_TRUE(a.ok() && b.ok() && fa.ok() && fb.ok());
  EXPECT_EQ(a->knn_vote, b->knn_vote);
  EXPECT_EQ(a->kde_log_likelihood, b->kde_log_likelihood);
  EXPECT_EQ(a->p_success, fa->p_success);  // the GP reads only the metrics
  // The full model does see the moved columns (else the invariance above would be vacuous).
  EXPECT_NE(fa->kde_log_likelihood, fb->kde_log_likelihood);

  for (int q = 0; q < queries.features.rows(); ++q) {
    Eigen::RowVectorXd z = queries.features.row(q);
    for (int d = 0; d < z.size(); ++d) {
      if (!m.histogram_mask[d]) z[d] = std::clamp((z[d] - m.feature_mean[d]) / m.feature_sd[d], -3.0, 3.0);
    }
    // Eq. 2 over the kept columns, brute force.
    std::vector<std::pair<double, int>> all, positives;
    for (int i = 0; i < m.demonstrations.rows(); ++i) {
      double d2 = 0.0;
      for (int d = 0; d < z.size(); ++d) {
        if (std::find(kDropped.begin(), kDropped.end(), d) != kDropped.end()) continue;
        d2 += full_model.metric_diagonal[d] * std::pow(z[d] - m.demonstrations(i, d), 2);
      }
      all.push_back({d2, i});
      if (m.demonstration_labels[i] == 1) positives.push_back({d2, i});
    }
    std::sort(all.begin(), all.end());
    std::sort(positives.begin(), positives.end());
    int pos = 0;
    for (int j = 0; j < m.knn_k; ++j) pos += m.demonstration_labels[all[j].second];
    EXPECT_DOUBLE_EQ(a->knn_vote[q], static_cast<double>(pos) / m.knn_k) << q;
    // Eq. 1: (1/k) sum_j prod_d N(e*_d; e_jd, h_d^2) over the kept active columns.
    double density = 0.0;
    for (int j = 0; j < m.kde_k; ++j) {
      double prod = 1.0;
      for (int d = 0; d < z.size(); ++d) {
        if (!(m.metric_diagonal[d] > 0.0)) continue;
        const double s = std::sqrt(m.metric_diagonal[d]), h = m.kde_bandwidths[d];
        const double u = s * (z[d] - m.demonstrations(positives[j].second, d)) / h;
        prod *= std::exp(-0.5 * u * u) / (std::sqrt(2.0 * M_PI) * h);
      }
      density += prod / m.kde_k;
    }
    EXPECT_NEAR(a->kde_log_likelihood[q], std::log(density), 1e-8) << q;
  }
}

TEST(FeatureSubsetTest, RejectsColumnsOutsideTheModelAndDroppingEveryWeightedColumn) {
  auto trained = Train(MakeTaskTrainingSet(80, 3), FastTrainOptions());
  ASSERT_TRUE(trained.ok()) << trained.status();
  auto outside = WithoutFeatureColumns(trained->model, {2, 16});
  EXPECT_EQ(outside.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(outside.status().message(), ::testing::HasSubstr("feature column 16 is outside [0, 16)"));
  std::vector<int> every(16);
  for (int d = 0; d < 16; ++d) every[d] = d;
  auto none_left = WithoutFeatureColumns(trained->model, every);
  EXPECT_EQ(none_left.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(none_left.status().message(), ::testing::HasSubstr("no column has a positive metric weight"));
}

}  // namespace
}  // namespace graspd::models
