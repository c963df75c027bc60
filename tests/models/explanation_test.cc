#include "models/task/explanation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "models/metric/standardizer.h"
#include "models/task/trainer.h"
#include "tests/models/task_data.h"

namespace graspd::models {
namespace {

using testing::FastTrainOptions;
using testing::MakeTaskTrainingSet;

const TaskPredictor& Predictor() {
  static const TaskPredictor* predictor = [] {
    auto trained = Train(MakeTaskTrainingSet(160, 21), FastTrainOptions());
    EXPECT_TRUE(trained.ok()) << trained.status();
    auto p = TaskPredictor::Create(trained->model);
    EXPECT_TRUE(p.ok()) << p.status();
    return new TaskPredictor(*std::move(p));
  }();
  return *predictor;
}

// Raw feature row whose standardized value is demonstration `i` (inverse of Standardizer).
Eigen::RowVectorXd RawDemonstration(const TrainedTaskModel& m, int i) {
  Eigen::RowVectorXd x = m.demonstrations.row(i);
  for (int d = 0; d < x.size(); ++d) {
    if (!m.histogram_mask[d]) x[d] = x[d] * m.feature_sd[d] + m.feature_mean[d];
  }
  return x;
}

int FirstPositive(const TrainedTaskModel& m, int skip = 0) {
  for (int i = 0; i < m.demonstration_labels.size(); ++i) {
    if (m.demonstration_labels[i] == 1 && skip-- == 0) return i;
  }
  return -1;
}

TEST(ExplanationTest, AGraspAtADemonstrationIsExplainedByThatDemonstration) {
  const TrainedTaskModel& m = Predictor().model();
  const int i = FirstPositive(m, 3);
  ASSERT_GE(i, 0);
  auto e = ExplainGrasps(Predictor(), RawDemonstration(m, i), 4);
  ASSERT_TRUE(e.ok()) << e.status();
  ASSERT_EQ(e->size(), 1u);
  EXPECT_EQ((*e)[0].nearest_demonstration, i);
  EXPECT_NEAR((*e)[0].distance, 0.0, 1e-9);
  ASSERT_EQ((*e)[0].features.size(), 4u);
  for (const FeatureContribution& f : (*e)[0].features) EXPECT_NEAR(f.contribution, 0.0, 1e-9);
}

TEST(ExplanationTest, ContributionsDecomposeTheDistanceToTheNearestPositive) {
  const TaskPredictor& p = Predictor();
  const TrainedTaskModel& m = p.model();
  const int D = p.feature_dimension();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd queries(6, D);
  for (int r = 0; r < queries.rows(); ++r) {
    queries.row(r) = RawDemonstration(m, FirstPositive(m, r));
    for (int d = 0; d < 10; ++d) queries(r, d) += 0.7 * normal(rng) * m.feature_sd[d];
  }
  auto explanations = ExplainGrasps(p, queries, D + 10);  // more than D: capped at the weighted ones
  ASSERT_TRUE(explanations.ok()) << explanations.status();
  const int weighted = static_cast<int>((m.metric_diagonal.array() > 0.0).count());
  ASSERT_GT(weighted, 0);
  for (int r = 0; r < queries.rows(); ++r) {
    const GraspExplanation& e = (*explanations)[r];
    ASSERT_EQ(static_cast<int>(e.features.size()), weighted);
    for (const FeatureContribution& f : e.features) EXPECT_GT(f.weight, 0.0) << f.name;
    // Brute force: the nearest positive demonstration in D_M (Eq. 2).
    Eigen::RowVectorXd z = queries.row(r);
    for (int d = 0; d < D; ++d) {
      if (!m.histogram_mask[d]) z[d] = std::clamp((z[d] - m.feature_mean[d]) / m.feature_sd[d], -3.0, 3.0);
    }
    double best = std::numeric_limits<double>::infinity();
    int best_row = -1;
    for (int i = 0; i < m.demonstrations.rows(); ++i) {
      if (m.demonstration_labels[i] != 1) continue;
      const double d2 = ((z - m.demonstrations.row(i)).array().square() * m.metric_diagonal.transpose().array()).sum();
      if (d2 < best) best = d2, best_row = i;
    }
    EXPECT_EQ(e.nearest_demonstration, best_row);
    EXPECT_NEAR(e.distance * e.distance, best, 1e-9 * (1.0 + best));
    // sum_d c_d (z_d - x*_d) = D_M^2, the list is sorted by |c_d|, and each entry is consistent.
    double sum = 0.0;
    for (std::size_t j = 0; j < e.features.size(); ++j) {
      const FeatureContribution& f = e.features[j];
      sum += f.contribution * (f.value - f.demonstration_value);
      EXPECT_NEAR(f.contribution, f.weight * (f.value - f.demonstration_value), 1e-12);
      EXPECT_DOUBLE_EQ(f.weight, m.metric_diagonal[f.feature]);
      EXPECT_EQ(f.name, m.feature_names[f.feature]);
      EXPECT_NEAR(f.value, z[f.feature], 1e-12);
      if (j > 0) EXPECT_GE(std::abs(e.features[j - 1].contribution), std::abs(f.contribution));
    }
    EXPECT_NEAR(sum, best, 1e-9 * (1.0 + best));
  }
}

TEST(ExplanationTest, TheFeatureMovedAwayFromTheDemonstrationLeads) {
  const TaskPredictor& p = Predictor();
  const TrainedTaskModel& m = p.model();
  // Column 0 carries the task label (tests/models/task_data.h), so LMNN gives it weight.
  ASSERT_GT(m.metric_diagonal[0], 0.0);
  Eigen::RowVectorXd q = RawDemonstration(m, FirstPositive(m, 1));
  q[0] += 1.5 * m.feature_sd[0];
  auto e = ExplainGrasps(p, q, 1);
  ASSERT_TRUE(e.ok()) << e.status();
  ASSERT_EQ((*e)[0].features.size(), 1u);
  // Unless another positive demonstration is closer, the shifted feature dominates; either way
  // the leading feature is the largest weighted difference to the nearest demonstration.
  const GraspExplanation& x = (*e)[0];
  if (x.nearest_demonstration == FirstPositive(m, 1)) {
    EXPECT_EQ(x.features[0].feature, 0);
    const double z0 = std::min(m.demonstrations(FirstPositive(m, 1), 0) + 1.5, kStandardizedClip);
    EXPECT_NEAR(x.features[0].contribution, m.metric_diagonal[0] * (z0 - m.demonstrations(FirstPositive(m, 1), 0)), 1e-9);
  }
  EXPECT_GT(x.distance, 0.0);
}

// A query feature far outside the training distribution (a real sensor's colour statistics
// against rendered clouds) counts as 3 sd: same votes, KDE and explanation as at 3 sd.
TEST(ExplanationTest, FarOutFeaturesAreClippedAtThreeSd) {
  const TaskPredictor& p = Predictor();
  const TrainedTaskModel& m = p.model();
  Eigen::MatrixXd q(2, p.feature_dimension());
  q.row(0) = RawDemonstration(m, FirstPositive(m, 2));
  q.row(1) = q.row(0);
  q(0, 1) = m.feature_mean[1] + 50.0 * m.feature_sd[1];
  q(1, 1) = m.feature_mean[1] + kStandardizedClip * m.feature_sd[1];
  auto batch = p.Predict(q, Eigen::MatrixXd());
  ASSERT_TRUE(batch.ok()) << batch.status();
  EXPECT_EQ(batch->knn_vote[0], batch->knn_vote[1]);
  EXPECT_NEAR(batch->kde_log_likelihood[0], batch->kde_log_likelihood[1], 1e-9);
  auto e = ExplainGrasps(p, q, 3);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ((*e)[0].nearest_demonstration, (*e)[1].nearest_demonstration);
  EXPECT_NEAR((*e)[0].distance, (*e)[1].distance, 1e-9);
}

TEST(ExplanationTest, RejectsBadInput) {
  const TaskPredictor& p = Predictor();
  const Eigen::MatrixXd ok = Eigen::MatrixXd::Zero(1, p.feature_dimension());
  EXPECT_EQ(ExplainGrasps(p, ok, 0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ExplainGrasps(p, Eigen::MatrixXd::Zero(1, 3), 2).status().code(), absl::StatusCode::kInvalidArgument);
  Eigen::MatrixXd nan = ok;
  nan(0, 2) = std::numeric_limits<double>::quiet_NaN();
  const auto status = ExplainGrasps(p, nan, 2).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("column 2"), std::string::npos) << status;
  auto empty = ExplainGrasps(p, Eigen::MatrixXd(0, p.feature_dimension()), 3);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
}

}  // namespace
}  // namespace graspd::models
