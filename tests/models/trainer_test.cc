#include "models/task/trainer.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "models/task/model_card.h"
#include "models/task/task_predictor.h"
#include "tests/models/task_data.h"

namespace graspd::models {
namespace {

using testing::FastTrainOptions;
using testing::MakeTaskTrainingSet;

TEST(TrainerTest, LearnsInformativeFeaturesMetricsAndReportsEvaluation) {
  // shift 0.7: the label features overlap, so the 8 noise features hurt Euclidean k-NN.
  const TrainingSet data = MakeTaskTrainingSet(200, 3, 0.7);
  TrainOptions options = FastTrainOptions();
  options.evaluation_splits = 8;
  auto r = Train(data, options);
  ASSERT_TRUE(r.ok()) << r.status();
  const TrainingReport& rep = r->report;
  // LMNN weights: the two label-carrying features (0, 3) outweigh every standardized noise
  // feature (histogram columns keep their small raw scale, so their weights are not comparable).
  const Eigen::VectorXd& w = rep.feature_weights;
  for (int d = 0; d < 10; ++d) {
    if (d == 0 || d == 3) continue;
    EXPECT_GT(std::min(w[0], w[3]), w[d]) << "feature " << d;
  }
  ASSERT_EQ(rep.knn.lmnn_accuracy.size(), 8u);
  EXPECT_GT(rep.knn.lmnn_mean, 0.75);
  EXPECT_GT(rep.knn.lmnn_mean, rep.knn.euclidean_mean);
  EXPECT_EQ(rep.knn.lmnn_confusion.counts.sum(), 8 * 60);  // 30 % of 200 per split
  EXPECT_EQ(rep.knn.weight_mean.size(), 16);
  // t-test picks the two metrics success depends on (1 and 4), smallest p first.
  ASSERT_TRUE(rep.has_gp);
  ASSERT_EQ(rep.selected_metrics.size(), 3u);
  EXPECT_TRUE((rep.selected_metrics[0] == 1 && rep.selected_metrics[1] == 4) ||
              (rep.selected_metrics[0] == 4 && rep.selected_metrics[1] == 1));
  EXPECT_LT(rep.metric_tests[1].p_value, 1e-6);
  EXPECT_GT(rep.gp_auc_mean, 0.85);
  ASSERT_EQ(rep.gp_auc.size(), 2u);
  EXPECT_EQ(rep.gp_roc.front().false_positive_rate, 0.0);
  EXPECT_EQ(rep.gp_roc.back().true_positive_rate, 1.0);
  EXPECT_EQ(rep.gp_confusion.counts.sum(), 2 * 40);
  EXPECT_NEAR(rep.pca_explained_variance_ratio.sum(), 1.0, 1e-12);
  // Model metadata.
  const TrainedTaskModel& m = r->model;
  EXPECT_EQ(m.task, "pouring");
  EXPECT_EQ(m.gripper, "parallel_jaw_85");
  EXPECT_EQ(m.feature_names[10], "hist0");
  EXPECT_EQ(m.demonstrations.rows(), 200);
  EXPECT_EQ(m.gp_inputs.rows(), 200);
  EXPECT_EQ(m.data_hash.rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(m.training_metrics.at("num_demonstrations"), 200.0);
  EXPECT_EQ(m.training_metrics.at("gp_auc_mean"), rep.gp_auc_mean);
  EXPECT_EQ(m.training_options.at("seed"), "7");
  // The model card names the task, the evaluation and the selected metrics.
  const std::string card = ModelCardMarkdown(m, rep);
  EXPECT_NE(card.find("# Task model: pouring"), std::string::npos);
  EXPECT_NE(card.find("LMNN k-NN"), std::string::npos);
  EXPECT_NE(card.find("| m1 |"), std::string::npos);
  EXPECT_NE(card.find("AUC over 2 random 80/20 splits"), std::string::npos);
  // Histogram columns pass through standardization unchanged.
  EXPECT_EQ(m.feature_mean[12], 0.0);
  EXPECT_EQ(m.demonstrations(5, 12), data.features(5, 12));
}

TEST(TrainerTest, SameSeedSameModelAndDataHashTracksData) {
  const TrainingSet data = MakeTaskTrainingSet(120, 4);
  auto a = Train(data, FastTrainOptions());
  auto b = Train(data, FastTrainOptions());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->model.metric_diagonal, b->model.metric_diagonal);
  EXPECT_EQ(a->model.gp_length_scales, b->model.gp_length_scales);
  EXPECT_EQ(a->model.gp_cholesky, b->model.gp_cholesky);
  EXPECT_EQ(a->model.data_hash, b->model.data_hash);
  EXPECT_EQ(a->report.knn.lmnn_accuracy, b->report.knn.lmnn_accuracy);
  TrainingSet changed = data;
  changed.features(7, 2) += 1e-9;
  EXPECT_NE(TrainingDataHash(changed), TrainingDataHash(data));
}

TEST(TrainerTest, ProgressIsMonotoneEndsAtOneAndDoesNotChangeTheModel) {
  const TrainingSet data = MakeTaskTrainingSet(120, 4);
  std::vector<std::pair<std::string, double>> calls;
  TrainOptions o = FastTrainOptions();
  o.progress = [&calls](const std::string& stage, double fraction) { calls.emplace_back(stage, fraction); };
  auto with = Train(data, o);
  auto without = Train(data, FastTrainOptions());
  ASSERT_TRUE(with.ok() && without.ok()) << with.status();
  ASSERT_GT(calls.size(), 20u);  // LMNN steps and GP starts move it, not only stage changes
  for (std::size_t i = 0; i < calls.size(); ++i) {
    EXPECT_GE(calls[i].second, 0.0) << i;
    EXPECT_LE(calls[i].second, 1.0) << i;
    if (i > 0) EXPECT_GE(calls[i].second, calls[i - 1].second) << i << " " << calls[i].first;
  }
  EXPECT_EQ(calls.back().second, 1.0);
  EXPECT_EQ(std::count_if(calls.begin(), calls.end(), [](const auto& c) { return c.second == 1.0; }), 1);
  // Every stage shows up, in pipeline order.
  std::vector<std::string> stages;
  for (const auto& c : calls) {
    if (stages.empty() || stages.back() != c.first) stages.push_back(c.first);
  }
  EXPECT_EQ(stages, (std::vector<std::string>{"k-NN evaluation", "LMNN", "KDE", "GP evaluation", "GP"}));
  // Progress reached past the k-NN evaluation before the final LMNN started.
  const auto first_lmnn = std::find_if(calls.begin(), calls.end(), [](const auto& c) { return c.first == "LMNN"; });
  EXPECT_GT(first_lmnn->second, 0.05);
  EXPECT_EQ(with->model.metric_diagonal, without->model.metric_diagonal);
  EXPECT_EQ(with->model.gp_cholesky, without->model.gp_cholesky);
  EXPECT_EQ(with->report.knn.lmnn_accuracy, without->report.knn.lmnn_accuracy);
  // A failing Train never reports 1.
  calls.clear();
  TrainingSet bad = data;
  bad.task_labels.setZero();
  EXPECT_FALSE(Train(bad, o).ok());
  for (const auto& c : calls) EXPECT_LT(c.second, 1.0);
}

TEST(TrainerTest, GpSubsetCapAndFeatureOnlyModel) {
  const TrainingSet data = MakeTaskTrainingSet(150, 8);
  TrainOptions o = FastTrainOptions();
  o.gp_max_points = 60;
  o.evaluation_splits = 0;
  o.gp_evaluation_splits = 0;
  auto r = Train(data, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->model.gp_inputs.rows(), 60);
  EXPECT_TRUE(r->report.knn.lmnn_accuracy.empty());
  auto features_only = Train(data.features, data.task_labels, data.feature_names, data.histogram_mask, o);
  ASSERT_TRUE(features_only.ok()) << features_only.status();
  EXPECT_FALSE(features_only->model.has_gp());
  auto p = TaskPredictor::Create(features_only->model);
  ASSERT_TRUE(p.ok());
  auto pred = p->Predict(data.features.topRows(5), data.metrics.topRows(5));
  ASSERT_TRUE(pred.ok());
  EXPECT_FALSE(pred->has_gp);
}

TEST(TrainerTest, RejectsBadInputWithClearMessages) {
  TrainingSet data = MakeTaskTrainingSet(40, 1);
  TrainOptions o = FastTrainOptions();
  TrainingSet one_class = data;
  one_class.task_labels.setOnes();
  auto r = Train(one_class, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("both classes"), std::string::npos) << r.status();
  TrainingSet one_success = data;
  one_success.success_labels.setZero();
  r = Train(one_success, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("success labels: all 40 rows are class 0"), std::string::npos) << r.status();
  TrainingSet nan = data;
  nan.features(9, 4) = std::nan("");
  r = Train(nan, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("row 9 column 4 (f4)"), std::string::npos) << r.status();
  TrainingSet bad_label = data;
  bad_label.task_labels[3] = 2;
  r = Train(bad_label, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("row 3 is 2"), std::string::npos) << r.status();
  o.task.clear();
  EXPECT_FALSE(Train(data, o).ok());
}

}  // namespace
}  // namespace graspd::models
