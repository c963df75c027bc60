#include "models/task/trainer.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

#include "models/metric/knn_classifier.h"
#include "models/task/model_card.h"
#include "models/task/task_predictor.h"
#include "tests/models/task_data.h"

namespace graspd::models {
namespace {

using testing::FastTrainOptions;
using testing::MakeTaskTrainingSet;


// Every markdown table in `md` has a separator row right under its header and as many cells in
// each row as in the header (a renderer drops a table whose separator row is short).
void ExpectWellFormedMarkdownTables(const std::string& md) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < md.size()) {
    std::size_t end = md.find('\n', start);
    if (end == std::string::npos) end = md.size();
    lines.push_back(md.substr(start, end - start));
    start = end + 1;
  }
  auto cells = [](const std::string& line) { return std::count(line.begin(), line.end(), '|') - 1; };
  int tables = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const bool row = !lines[i].empty() && lines[i][0] == '|';
    const bool starts = row && (i == 0 || lines[i - 1].empty() || lines[i - 1][0] != '|');
    if (!starts) continue;
    ++tables;
    ASSERT_LT(i + 1, lines.size()) << lines[i];
    EXPECT_EQ(lines[i + 1].find_first_not_of("|-"), std::string::npos) << "no separator under: " << lines[i];
    for (std::size_t j = i + 1; j < lines.size() && !lines[j].empty() && lines[j][0] == '|'; ++j) {
      EXPECT_EQ(cells(lines[j]), cells(lines[i])) << "header: " << lines[i] << "\nrow: " << lines[j];
    }
  }
  EXPECT_GE(tables, 3);
}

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
  EXPECT_NE(card.find("| true \\ predicted |"), std::string::npos);
  ExpectWellFormedMarkdownTables(card);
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

// KdeOptions::input_floor reaches the final KDE: every active bandwidth >= f sqrt(m_d), the
// ones below it before are raised, the k-NN filter is untouched, and the option is recorded.
TEST(TrainerTest, KdeInputFloorBoundsTheStoredBandwidths) {
  const TrainingSet data = MakeTaskTrainingSet(120, 4);
  auto plain = Train(data, FastTrainOptions());
  TrainOptions options = FastTrainOptions();
  options.kde.input_floor = 0.5;
  auto floored = Train(data, options);
  ASSERT_TRUE(plain.ok() && floored.ok()) << floored.status();
  EXPECT_EQ(plain->model.metric_diagonal, floored->model.metric_diagonal);
  const Eigen::VectorXd& m = floored->model.metric_diagonal;
  int raised = 0;
  for (Eigen::Index d = 0; d < m.size(); ++d) {
    if (m[d] <= 0.0) continue;
    const double bound = 0.5 * std::sqrt(m[d]);
    EXPECT_GE(floored->model.kde_bandwidths[d], bound * (1 - 1e-12)) << d;
    EXPECT_DOUBLE_EQ(floored->model.kde_bandwidths[d], std::max(plain->model.kde_bandwidths[d], bound)) << d;
    raised += plain->model.kde_bandwidths[d] < bound;
  }
  EXPECT_GT(raised, 0);
  EXPECT_EQ(floored->model.training_options.at("kde_input_floor"), "0.5");
  EXPECT_EQ(plain->model.training_options.count("kde_input_floor"), 0u);
  // The card counts the kernels at the smallest bandwidth.
  const long active = (m.array() > 0.0).count();
  const std::string card = ModelCardMarkdown(floored->model, floored->report, 5);
  EXPECT_NE(card.find(absl::StrCat("- KDE bandwidths (embedded units) over ", active, " active dimensions: smallest ")),
            std::string::npos)
      << card.substr(0, 600);
}

// The card says whether the final LMNN descent finished: with a budget of 3 steps it did not,
// the budget is recorded, and the metric differs from the default fit's; the default budget is
// not recorded (models trained before the option keep their bytes).
TEST(TrainerTest, CardSaysWhetherTheLmnnFitConverged) {
  const TrainingSet data = MakeTaskTrainingSet(120, 4);
  auto full = Train(data, FastTrainOptions());
  TrainOptions options = FastTrainOptions();
  options.lmnn.max_iterations = 3;
  auto short_fit = Train(data, options);
  ASSERT_TRUE(full.ok() && short_fit.ok()) << short_fit.status();
  EXPECT_EQ(short_fit->report.lmnn.iterations, 3);
  EXPECT_FALSE(short_fit->report.lmnn.converged);
  EXPECT_TRUE(full->report.lmnn.converged) << full->report.lmnn.iterations << " steps";
  EXPECT_NE(full->model.metric_diagonal, short_fit->model.metric_diagonal);
  EXPECT_EQ(short_fit->model.training_options.at("lmnn_max_iterations"), "3");
  EXPECT_EQ(full->model.training_options.count("lmnn_max_iterations"), 0u);
  const std::string short_card = ModelCardMarkdown(short_fit->model, short_fit->report, 5);
  EXPECT_NE(short_card.find("- LMNN final fit: 3 steps, not converged (step budget spent); loss "), std::string::npos)
      << short_card.substr(0, 800);
  const std::string full_card = ModelCardMarkdown(full->model, full->report, 5);
  EXPECT_NE(full_card.find(absl::StrCat("- LMNN final fit: ", full->report.lmnn.iterations, " steps, converged; loss ",
                                        absl::StrFormat("%.6g -> %.6g\n", full->report.lmnn.loss_history.front(),
                                                        full->report.lmnn.loss_history.back()))),
            std::string::npos)
      << full_card.substr(0, 800);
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

// Objects (groups) of 24 rows. Feature 0 carries the class in every object (+-0.9 + N(0, 1));
// features 1..3 are N(0, 1) noise; features 4..6 are small-scale histogram-like columns (not
// standardized, sd ~0.03, so Euclidean k-NN hardly sees them). Without `identifying` they are
// noise too; with it they are the object's own centroid (they identify the object) plus a class
// shift of +-0.06 whose sign each object draws at random, + tiny noise: within an object they
// separate the classes (LMNN weights them up), across objects the shift means nothing, so they
// carry nothing to a new object.
TrainingSet MakeGroupedSet(int objects, std::uint64_t seed, bool identifying, int first_group = 0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  constexpr int kRows = 24, D = 7;
  TrainingSet data;
  data.features.resize(objects * kRows, D);
  data.task_labels.resize(objects * kRows);
  data.groups.resize(objects * kRows);
  data.histogram_mask = {false, false, false, false, true, true, true};
  for (int g = 0; g < objects; ++g) {
    Eigen::VectorXd centroid(D);
    std::vector<bool> signs(D);
    for (int d = 0; d < D; ++d) centroid[d] = 0.03 * normal(rng), signs[d] = uniform(rng) < 0.5;
    const double rate = 0.5;
    for (int r = 0; r < kRows; ++r) {
      const int i = g * kRows + r;
      const int label = uniform(rng) < rate ? 1 : 0;
      data.task_labels[i] = label;
      data.groups[i] = first_group + g;
      data.features(i, 0) = (label ? 0.9 : -0.9) + normal(rng);
      for (int d = 1; d < 4; ++d) data.features(i, d) = normal(rng);
      for (int d = 4; d < D; ++d) {
        data.features(i, d) = identifying ? centroid[d] + (signs[d] ? 0.06 : -0.06) * (label ? 1 : -1) + 0.002 * normal(rng)
                                          : 0.03 * normal(rng);
      }
    }
  }
  return data;
}

double HeldOutAccuracy(const TrainedTaskModel& m, const TrainingSet& test) {
  Eigen::MatrixXd Z = (test.features.rowwise() - m.feature_mean.transpose()).array().rowwise() /
                      m.feature_sd.transpose().array();
  auto knn = KnnClassifier::Create(m.demonstrations, m.demonstration_labels, m.metric_diagonal, m.knn_k);
  EXPECT_TRUE(knn.ok()) << knn.status();
  return static_cast<double>((knn->Predict(Z).labels.array() == test.task_labels.array()).count()) /
         test.task_labels.size();
}

TEST(TrainerTest, GroupedSelectionShrinksObjectIdentifyingLmnnWeightsAndGeneralizes) {
  TrainOptions o = FastTrainOptions();
  o.evaluation_splits = 0;
  o.task = "lift_up";
  const TrainingSet plain = MakeGroupedSet(20, 3, false);
  const TrainingSet identifying = MakeGroupedSet(20, 3, true);
  auto a = Train(plain, o);
  auto b = Train(identifying, o);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  ASSERT_EQ(a->report.knn_selection_folds_used, 5);
  ASSERT_EQ(b->report.shrinkage_cv_accuracy.size(), o.lmnn_shrinkage_grid.size());
  EXPECT_GT(b->report.lmnn_shrinkage, a->report.lmnn_shrinkage)
      << "plain " << a->report.lmnn_shrinkage << ", identifying " << b->report.lmnn_shrinkage << " cv "
      << ::testing::PrintToString(a->report.shrinkage_cv_accuracy) << " / "
      << ::testing::PrintToString(b->report.shrinkage_cv_accuracy) << " w " << b->report.lmnn.diagonal.transpose();
  // The chosen lambda is the best candidate.
  const auto& acc = b->report.shrinkage_cv_accuracy;
  EXPECT_EQ(*std::max_element(acc.begin(), acc.end()),
            acc[std::find(o.lmnn_shrinkage_grid.begin(), o.lmnn_shrinkage_grid.end(), b->report.lmnn_shrinkage) -
                o.lmnn_shrinkage_grid.begin()]);
  // Recorded in the model metadata and the card.
  EXPECT_EQ(b->model.training_metrics.at("lmnn_shrinkage"), b->report.lmnn_shrinkage);
  // Step 5c only ever loosens the majority vote.
  EXPECT_GE(b->model.knn_min_positive, 1);
  EXPECT_LE(b->model.knn_min_positive, 3);
  EXPECT_TRUE(b->model.training_metrics.count("grouped_cv_knn_accuracy/lambda_1"));
  EXPECT_NE(ModelCardMarkdown(b->model, b->report).find("Object-grouped model selection"), std::string::npos);
  // On 40 new objects the selected model is at least as accurate as pure LMNN (grid {0}).
  TrainOptions pure = o;
  pure.lmnn_shrinkage_grid = {0.0};
  auto c = Train(identifying, pure);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->report.lmnn_shrinkage, 0.0);
  const TrainingSet fresh = MakeGroupedSet(40, 99, true, 1000);
  const double selected = HeldOutAccuracy(b->model, fresh), unshrunk = HeldOutAccuracy(c->model, fresh);
  std::string cv;
  for (double v : b->report.shrinkage_cv_accuracy) cv += " " + std::to_string(v);
  EXPECT_GE(selected, unshrunk) << "selected " << selected << " (lambda " << b->report.lmnn_shrinkage
                                << "), pure LMNN " << unshrunk << "; grouped CV:" << cv;
  // Deterministic for a seed.
  auto again = Train(identifying, o);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->report.shrinkage_cv_accuracy, b->report.shrinkage_cv_accuracy);
  EXPECT_EQ(again->model.metric_diagonal, b->model.metric_diagonal);
}

// Cross-object LMNN pairs (TrainOptions::lmnn_cross_group, lmnn.h) on the same object-identifying
// columns: unshrunk (grid {0}), the paper's pairs weight columns 4..6 (which separate the classes
// within an object only) well above what cross-object pairs give them (measured: about twice),
// and the cross-object model is at least as accurate on 40 new objects.
TEST(TrainerTest, CrossObjectLmnnPairsDoNotLearnObjectIdentityAndAreRecorded) {
  TrainOptions o = FastTrainOptions();
  o.evaluation_splits = 0;
  o.task = "lift_up";
  o.lmnn_shrinkage_grid = {0.0};
  const TrainingSet identifying = MakeGroupedSet(20, 3, true);
  TrainOptions paper_options = o;
  paper_options.lmnn_cross_group = false;
  auto cross = Train(identifying, o);
  auto paper = Train(identifying, paper_options);
  ASSERT_TRUE(cross.ok()) << cross.status();
  ASSERT_TRUE(paper.ok()) << paper.status();
  const Eigen::VectorXd& wc = cross->model.metric_diagonal;
  const Eigen::VectorXd& wp = paper->model.metric_diagonal;
  // Relative weight of the identifying columns against the class column 0 (sd ~0.03 columns:
  // compare w_d var_d, the share of the squared distance).
  const auto identity_share = [&](const Eigen::VectorXd& w) {
    const Eigen::MatrixXd& Z = cross->model.demonstrations;
    const Eigen::RowVectorXd mean = Z.colwise().mean();
    const Eigen::VectorXd var = (Z.rowwise() - mean).array().square().colwise().mean().transpose();
    return (w.segment(4, 3).cwiseProduct(var.segment(4, 3))).sum() / (w[0] * var[0]);
  };
  EXPECT_LT(identity_share(wc), 0.75 * identity_share(wp)) << "cross " << wc.transpose() << "\npaper " << wp.transpose();
  const TrainingSet fresh = MakeGroupedSet(40, 99, true, 1000);
  const double acc_cross = HeldOutAccuracy(cross->model, fresh), acc_paper = HeldOutAccuracy(paper->model, fresh);
  EXPECT_GE(acc_cross, acc_paper) << "cross " << acc_cross << ", paper " << acc_paper;
  EXPECT_EQ(cross->model.training_options.at("lmnn_cross_group"), "true");
  EXPECT_EQ(paper->model.training_options.at("lmnn_cross_group"), "false");
  // Without groups the option has no effect: the paper's LMNN.
  TrainingSet ungrouped = identifying;
  ungrouped.groups.resize(0);
  auto u1 = Train(ungrouped, o);
  auto u2 = Train(ungrouped, paper_options);
  ASSERT_TRUE(u1.ok() && u2.ok());
  EXPECT_EQ(u1->model.metric_diagonal, u2->model.metric_diagonal);
  EXPECT_EQ(u1->model.training_options.at("lmnn_cross_group"), "false");
}

// Step 5c on a rare-positive task (as cap in the zoo: ~5 % positives): objects of 24 rows, 2 of
// them task-compatible; feature 0 carries the class (+-1.5 + N(0, 1)), features 1..3 are noise.
// A positive's 5 nearest neighbours are then mostly negatives, so the majority vote rejects the
// positives of many held-out objects (their answer would be empty) while 1 or 2 of 5 keeps them.
TrainingSet MakeRarePositiveSet(int objects, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  constexpr int kRows = 24, kPositives = 1, D = 4;
  TrainingSet data;
  data.features.resize(objects * kRows, D);
  data.task_labels.resize(objects * kRows);
  data.groups.resize(objects * kRows);
  for (int g = 0; g < objects; ++g) {
    for (int r = 0; r < kRows; ++r) {
      const int i = g * kRows + r, label = r < kPositives ? 1 : 0;
      data.task_labels[i] = label;
      data.groups[i] = g;
      data.features(i, 0) = (label ? 1.5 : -1.5) + normal(rng);
      for (int d = 1; d < D; ++d) data.features(i, d) = normal(rng);
    }
  }
  return data;
}

TEST(TrainerTest, GroupedSelectionLowersTheVoteThresholdWhereTheMajorityLeavesObjectsUnanswered) {
  TrainOptions o = FastTrainOptions();
  o.evaluation_splits = 0;
  o.task = "cap";
  const TrainingSet data = MakeRarePositiveSet(20, 8);
  auto r = Train(data, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const TrainingReport& rep = r->report;
  ASSERT_EQ(rep.vote_threshold_cv_satisfied.size(), 5u);
  ASSERT_EQ(rep.vote_threshold_cv_answered.size(), 5u);
  const std::string cv = ::testing::PrintToString(rep.vote_threshold_cv_satisfied) + " answered " +
                         ::testing::PrintToString(rep.vote_threshold_cv_answered);
  for (std::size_t t = 0; t < 5; ++t) {
    EXPECT_LE(rep.vote_threshold_cv_satisfied[t], rep.vote_threshold_cv_answered[t]) << cv;
    // A stricter threshold accepts a subset: never more objects answered.
    if (t > 0) EXPECT_LE(rep.vote_threshold_cv_answered[t], rep.vote_threshold_cv_answered[t - 1]) << cv;
  }
  EXPECT_LT(rep.vote_threshold_cv_answered[2], 1.0) << cv;  // the majority leaves objects empty
  ASSERT_GE(rep.knn_min_positive, 1);
  EXPECT_LT(rep.knn_min_positive, 3) << cv;
  const double best = rep.vote_threshold_cv_satisfied[static_cast<std::size_t>(rep.knn_min_positive - 1)];
  EXPECT_GT(best, rep.vote_threshold_cv_satisfied[2]) << cv;  // strictly better than the majority
  for (std::size_t t = 0; t < 3; ++t) EXPECT_LE(rep.vote_threshold_cv_satisfied[t], best) << cv;  // candidates 1..3
  // Recorded in the model, its metadata and card; the predictor applies it.
  EXPECT_EQ(r->model.knn_min_positive, rep.knn_min_positive);
  EXPECT_EQ(r->model.training_options.at("knn_min_positive"), std::to_string(rep.knn_min_positive));
  EXPECT_TRUE(r->model.training_metrics.count("grouped_cv_top1_satisfied/min_positive_1"));
  EXPECT_NE(ModelCardMarkdown(r->model, rep).find("k-NN vote threshold"), std::string::npos);
  // On 20 new objects, the chosen threshold answers more of them than the majority rule, and
  // the best accepted row by KDE is task-compatible on more of them.
  const TrainingSet fresh = MakeRarePositiveSet(20, 99);
  TrainedTaskModel majority_model = r->model;
  majority_model.knn_min_positive = 0;
  auto chosen = TaskPredictor::Create(r->model);
  auto majority = TaskPredictor::Create(majority_model);
  ASSERT_TRUE(chosen.ok() && majority.ok());
  auto a = chosen->Predict(fresh.features, Eigen::MatrixXd());
  auto b = majority->Predict(fresh.features, Eigen::MatrixXd());
  ASSERT_TRUE(a.ok() && b.ok());
  auto satisfied_objects = [&](const TaskPredictionBatch& p) {
    int satisfied = 0;
    for (int g = 0; g < 20; ++g) {
      int best_row = -1;
      for (int i = g * 24; i < (g + 1) * 24; ++i) {
        if (p.knn_label[i] == 1 && (best_row < 0 || p.kde_log_likelihood[i] > p.kde_log_likelihood[best_row])) best_row = i;
      }
      satisfied += best_row >= 0 && fresh.task_labels[best_row] == 1;
    }
    return satisfied;
  };
  EXPECT_GT(a->knn_label.sum(), b->knn_label.sum());
  EXPECT_GT(satisfied_objects(*a), satisfied_objects(*b)) << cv;
  // Off: the majority rule.
  TrainOptions off = o;
  off.select_vote_threshold = false;
  auto plain = Train(data, off);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->model.knn_min_positive, 0);
  EXPECT_TRUE(plain->report.vote_threshold_cv_satisfied.empty());
  EXPECT_EQ(plain->model.metric_diagonal, r->model.metric_diagonal);  // 5c changes only the threshold
}

// 160 rows of 16 objects (10 each), the same objects for the features and the metrics.
TrainingSet SixteenObjects() {
  TrainingSet data = MakeTaskTrainingSet(160, 5);
  data.groups.resize(160);
  for (int i = 0; i < 160; ++i) data.groups[i] = i / 10;
  data.metric_groups = data.groups;
  return data;
}

TEST(TrainerTest, GroupedSelectionChoosesTheGpVariantAndRecordsIt) {
  const TrainingSet data = SixteenObjects();
  TrainOptions o = FastTrainOptions();
  o.gp_variant_grid = {{1, 1}, {2, 2}, {6, 6}};
  auto r = Train(data, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const TrainingReport& rep = r->report;
  ASSERT_EQ(rep.gp_variants.size(), 3u);
  ASSERT_GE(rep.gp_variant_chosen, 0);
  EXPECT_EQ(rep.gp_selection_folds_used, 5);
  // success depends on m1 and m4: one metric cannot carry it, so 1 x 1 loses.
  EXPECT_NE(rep.gp_variant_chosen, 0) << rep.gp_variant_cv_auc[0] << " " << rep.gp_variant_cv_auc[1];
  for (std::size_t v = 0; v < 3; ++v) EXPECT_LE(rep.gp_variant_cv_auc[v], rep.gp_variant_cv_auc[rep.gp_variant_chosen]);
  EXPECT_EQ(static_cast<int>(r->model.selected_metrics.size()), rep.gp_variant.num_selected_metrics);
  EXPECT_EQ(r->model.pca_components.cols(), rep.gp_variant.num_components);
  EXPECT_EQ(r->model.training_options.at("num_components"), std::to_string(rep.gp_variant.num_components));
  EXPECT_TRUE(r->model.training_metrics.count("grouped_cv_gp_auc/1x1"));
  // Groups of the wrong size are rejected.
  TrainingSet bad = data;
  bad.groups.resize(5);
  auto e = Train(bad, o);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("5 groups"), std::string::npos) << e.status();
}

// Step 5d: with the metric rows' objects the model gets a within-object ranker. Success here is
// m1 + 0.8 m4 + noise > 0 (task_data.h): the ranker weighs m1 and m4 in that ratio, and the
// predictor's success_rank on the GP rows is the ranker's score of those metric rows.
TEST(TrainerTest, GroupedTrainingFitsTheWithinObjectSuccessRanker) {
  const TrainingSet data = SixteenObjects();
  TrainOptions o = FastTrainOptions();
  o.gp_variant_grid = {{6, 3}};
  auto r = Train(data, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const TrainedTaskModel& m = r->model;
  ASSERT_TRUE(m.has_ranker());
  ASSERT_EQ(m.rank_weights.size(), 6);
  EXPECT_GT(m.rank_weights[1], 0.0);
  EXPECT_NEAR(m.rank_weights[4] / m.rank_weights[1], 0.8, 0.3);
  for (int j : {0, 2, 3, 5}) EXPECT_LT(std::abs(m.rank_weights[j]), 0.5 * m.rank_weights[1]) << "noise metric " << j;
  const double cv = m.training_metrics.at("grouped_cv_ranker_auc_within_object");
  EXPECT_GT(cv, 0.85);
  EXPECT_LE(cv, 1.0);
  EXPECT_TRUE(m.training_metrics.count("grouped_cv_gp_auc_within_object"));
  EXPECT_EQ(m.training_metrics.at("ranker_pairs"), static_cast<double>(r->report.ranker.pairs));
  absl::StatusOr<TaskPredictor> predictor = TaskPredictor::Create(m);
  ASSERT_TRUE(predictor.ok()) << predictor.status();
  auto batch = predictor->Predict(data.features.topRows(20), data.metrics.topRows(20));
  ASSERT_TRUE(batch.ok()) << batch.status();
  const Eigen::VectorXd expected = r->report.ranker.Score(data.metrics.topRows(20));
  for (int i = 0; i < 20; ++i) EXPECT_NEAR(batch->success_rank[i], expected[i], 1e-12) << i;
  // Off: no ranker, and the rest of the model is the same.
  o.fit_success_ranker = false;
  auto off = Train(data, o);
  ASSERT_TRUE(off.ok());
  EXPECT_FALSE(off->model.has_ranker());
  EXPECT_EQ(off->model.gp_inputs, m.gp_inputs);
  EXPECT_EQ(off->model.metric_diagonal, m.metric_diagonal);
  // The quadratic form (TrainOptions::ranker.form): its weights and clip go into the model, the
  // predictor scores with them, and nothing outside the ranker changes.
  o.fit_success_ranker = true;
  o.ranker.form = RankerForm::kQuadratic;
  auto quadratic = Train(data, o);
  ASSERT_TRUE(quadratic.ok()) << quadratic.status();
  const TrainedTaskModel& q = quadratic->model;
  ASSERT_TRUE(q.rank_quadratic);
  EXPECT_EQ(q.rank_clip, o.ranker.clip);
  ASSERT_EQ(q.rank_weights.size(), QuadraticColumns(6));
  EXPECT_EQ(q.rank_mean, m.rank_mean);
  EXPECT_EQ(q.gp_inputs, m.gp_inputs);
  EXPECT_EQ(q.training_options.at("ranker_form"), "quadratic");
  EXPECT_FALSE(m.training_options.count("ranker_form"));  // linear models keep their metadata
  absl::StatusOr<TaskPredictor> quadratic_predictor = TaskPredictor::Create(q);
  ASSERT_TRUE(quadratic_predictor.ok()) << quadratic_predictor.status();
  auto quadratic_batch = quadratic_predictor->Predict(data.features.topRows(20), data.metrics.topRows(20));
  ASSERT_TRUE(quadratic_batch.ok()) << quadratic_batch.status();
  const Eigen::VectorXd quadratic_expected = quadratic->report.ranker.Score(data.metrics.topRows(20));
  for (int i = 0; i < 20; ++i) {
    if (!std::isnan(batch->success_rank[i])) {
      EXPECT_NEAR(quadratic_batch->success_rank[i], quadratic_expected[i], 1e-12) << i;
    }
  }
  // Success is linear in the metrics here, so the quadratic form ranks about as well in CV.
  EXPECT_GT(q.training_metrics.at("grouped_cv_ranker_auc_within_object"), 0.8);
}

// Step 5d on its own rows, with the form and L2 chosen by grouped CV: 24 objects x 30 grasps
// where a grasp holds when |m2| < 0.8 (a peak no linear ranking can order), the other metrics
// noise shifted per object. The quadratic form wins the CV, the model keeps it, the ranker sees only its rows
// (24 objects, not the 16 of the GP's rows), and the GP is the same as without them.
TEST(TrainerTest, RankerSelectionChoosesTheFormOnItsOwnRows) {
  TrainingSet data = SixteenObjects();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  constexpr int kObjects = 24, kPerObject = 30;
  data.ranker_metrics.resize(kObjects * kPerObject, 6);
  data.ranker_success.resize(kObjects * kPerObject);
  data.ranker_groups.resize(kObjects * kPerObject);
  for (int i = 0; i < kObjects * kPerObject; ++i) {
    const double offset = 0.5 * static_cast<double>(i / kPerObject);  // a per-object shift no pair sees
    for (int j = 0; j < 6; ++j) data.ranker_metrics(i, j) = normal(rng) + (j == 2 ? 0.0 : offset);
    data.ranker_success[i] = std::abs(data.ranker_metrics(i, 2)) < 0.8 ? 1 : 0;
    data.ranker_groups[i] = 100 + i / kPerObject;
  }
  TrainOptions o = FastTrainOptions();
  o.gp_variant_grid = {{6, 3}};
  o.ranker_candidates = RankerSelectionGrid();
  auto r = Train(data, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const TrainingReport& rep = r->report;
  ASSERT_EQ(rep.ranker_candidates.size(), 8u);
  ASSERT_EQ(rep.ranker_candidate_cv_within_auc.size(), 8u);
  ASSERT_GE(rep.ranker_chosen, 0);
  for (double auc : rep.ranker_candidate_cv_within_auc) EXPECT_LE(auc, rep.ranker_cv_within_auc);
  EXPECT_EQ(rep.ranker_cv_within_auc, rep.ranker_candidate_cv_within_auc[static_cast<std::size_t>(rep.ranker_chosen)]);
  for (int c = 0; c < 4; ++c) EXPECT_LT(rep.ranker_candidate_cv_within_auc[c], 0.65) << "linear " << c;
  EXPECT_GT(rep.ranker_cv_within_auc, 0.85);
  EXPECT_EQ(rep.ranker_options.form, RankerForm::kQuadratic);
  EXPECT_EQ(rep.ranker_options.l2, rep.ranker_candidates[static_cast<std::size_t>(rep.ranker_chosen)].l2);
  EXPECT_EQ(rep.ranker.groups_used, kObjects);
  EXPECT_EQ(rep.ranker_rows, kObjects * kPerObject);
  const TrainedTaskModel& m = r->model;
  ASSERT_TRUE(m.rank_quadratic);
  ASSERT_EQ(m.rank_weights.size(), QuadraticColumns(6));
  EXPECT_EQ(m.training_options.at("ranker_form"), "quadratic");
  EXPECT_EQ(m.training_options.at("ranker_l2"), absl::StrCat(rep.ranker_options.l2));
  EXPECT_EQ(m.training_options.at("ranker_candidates"),
            "linear:0.001,linear:0.01,linear:0.03,linear:0.1,quadratic:0.001,quadratic:0.01,quadratic:0.03,quadratic:0.1");
  EXPECT_EQ(m.training_metrics.at("ranker_rows"), kObjects * kPerObject);
  EXPECT_EQ(m.training_metrics.at("grouped_cv_ranker_auc_within_object/linear_0.001"), rep.ranker_candidate_cv_within_auc[0]);
  const std::string card = ModelCardMarkdown(m, rep);
  EXPECT_NE(card.find("| quadratic | " + absl::StrCat(rep.ranker_options.l2)), std::string::npos) << card;
  EXPECT_NE(card.find("**(chosen)**"), std::string::npos);
  // The ranker's rows change the ranker and the data hash, not the GP.
  TrainingSet without = data;
  without.ranker_metrics.resize(0, 0);
  without.ranker_success.resize(0);
  without.ranker_groups.resize(0);
  auto w = Train(without, o);
  ASSERT_TRUE(w.ok()) << w.status();
  EXPECT_EQ(w->model.gp_inputs, m.gp_inputs);
  EXPECT_EQ(w->model.metric_diagonal, m.metric_diagonal);
  EXPECT_EQ(w->report.ranker.groups_used, 16);
  EXPECT_FALSE(w->model.training_metrics.count("ranker_rows"));
  EXPECT_NE(TrainingDataHash(without), TrainingDataHash(data));
  // Bad ranker rows are named and rejected.
  TrainingSet narrow = data;
  narrow.ranker_metrics.conservativeResize(Eigen::NoChange, 5);
  auto e = Train(narrow, o);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("ranker rows are 720 x 5"), std::string::npos) << e.status();
  TrainingSet nan = data;
  nan.ranker_metrics(7, 3) = std::nan("");
  e = Train(nan, o);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("ranker metrics"), std::string::npos) << e.status();
  TrainOptions bad = o;
  bad.ranker_candidates[3].l2 = 0.0;
  e = Train(data, bad);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("ranker_candidates[3] has l2 0"), std::string::npos) << e.status();
}

// Step 5e: with the feature rows' own metrics, the trainer weighs the KDE rank against the
// ranker's rank in COMBINED_RANK by the held-out objects' top-1 rows. Here the filter is good
// (most accepted rows are task-compatible) and success follows m1 + 0.8 m4, which the KDE does
// not see: the ranker alone (w = 0) picks a held top-1 row more often than the KDE alone (w = 1).
TEST(TrainerTest, GroupedTrainingChoosesTheKdeWeightOfTheCombinedRankOrder) {
  TrainingSet data = SixteenObjects();
  data.feature_metrics = data.metrics;
  data.feature_success = data.success_labels;
  TrainOptions o = FastTrainOptions();
  o.evaluation_splits = 0;
  o.gp_variant_grid = {{6, 3}};
  auto r = Train(data, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const TrainingReport& rep = r->report;
  EXPECT_EQ(rep.rank_weight_objects, 16);
  ASSERT_EQ(rep.rank_weight_grid, o.rank_kde_weight_grid);
  ASSERT_EQ(rep.rank_weight_cv_held_satisfied.size(), 5u);
  const std::string cv = ::testing::PrintToString(rep.rank_weight_cv_held_satisfied) + " satisfied " +
                         ::testing::PrintToString(rep.rank_weight_cv_satisfied) + " held " +
                         ::testing::PrintToString(rep.rank_weight_cv_held);
  for (std::size_t c = 0; c < 5; ++c) {
    EXPECT_LE(rep.rank_weight_cv_held_satisfied[c], std::min(rep.rank_weight_cv_satisfied[c], rep.rank_weight_cv_held[c])) << cv;
    EXPECT_GE(rep.rank_weight_cv_held_satisfied[c],
              rep.rank_weight_cv_satisfied[c] + rep.rank_weight_cv_held[c] - 1.0 - 1e-12) << cv;
  }
  EXPECT_GT(rep.rank_weight_cv_held[0], rep.rank_weight_cv_held[4] + 0.2) << cv;
  EXPECT_GT(rep.rank_weight_cv_satisfied[4], 0.8) << cv;
  // The best weight has the most held and task-compatible top-1 rows; 0.5 wins its ties.
  const auto best_at = std::find(o.rank_kde_weight_grid.begin(), o.rank_kde_weight_grid.end(), rep.rank_weight_best);
  ASSERT_NE(best_at, o.rank_kde_weight_grid.end()) << rep.rank_weight_best;
  const double best = rep.rank_weight_cv_held_satisfied[static_cast<std::size_t>(best_at - o.rank_kde_weight_grid.begin())];
  for (double v : rep.rank_weight_cv_held_satisfied) EXPECT_LE(v, best) << cv;
  if (rep.rank_weight_cv_held_satisfied[2] == best) EXPECT_EQ(rep.rank_weight_best, 0.5) << cv;
  // Wins minus losses against 0.5 is the difference of the counts; the sign test's p is the
  // binomial tail P(X >= wins), X ~ Bin(wins + losses, 1/2), summed here term by term.
  EXPECT_NEAR((rep.rank_weight_wins - rep.rank_weight_losses) / 16.0, best - rep.rank_weight_cv_held_satisfied[2], 1e-12);
  const int trials = rep.rank_weight_wins + rep.rank_weight_losses;
  double tail = 0.0;
  for (int k = rep.rank_weight_wins; k <= trials; ++k) {
    double choose = 1.0;
    for (int i = 1; i <= k; ++i) choose = choose * (trials - k + i) / i;
    tail += choose * std::pow(0.5, trials);
  }
  EXPECT_NEAR(rep.rank_weight_sign_test_p, rep.rank_weight_wins == 0 ? 1.0 : tail, 1e-12);
  EXPECT_EQ(rep.rank_kde_weight, rep.rank_weight_sign_test_p < 0.05 ? rep.rank_weight_best : 0.5);
  // With no significance asked (p < 1 suffices), the best weight is taken whenever it wins one object.
  TrainOptions any_p = o;
  any_p.rank_weight_max_p = 1.0;
  auto loose = Train(data, any_p);
  ASSERT_TRUE(loose.ok()) << loose.status();
  EXPECT_EQ(loose->report.rank_weight_best, rep.rank_weight_best);
  EXPECT_EQ(loose->model.rank_kde_weight, rep.rank_weight_wins > 0 ? rep.rank_weight_best : 0.5);
  // Recorded in the model, its metrics, options and card; the predictor accepts it.
  EXPECT_EQ(r->model.rank_kde_weight, rep.rank_kde_weight);
  EXPECT_EQ(r->model.training_metrics.at("rank_kde_weight"), rep.rank_kde_weight);
  EXPECT_EQ(r->model.training_metrics.at("grouped_cv_top1_held/kde_weight_0"), rep.rank_weight_cv_held[0]);
  EXPECT_EQ(r->model.training_options.at("rank_kde_weight_grid"), "0,0.25,0.5,0.75,1");
  const std::string card = ModelCardMarkdown(r->model, rep);
  EXPECT_NE(card.find("Weight of the KDE rank in COMBINED_RANK"), std::string::npos);
  ExpectWellFormedMarkdownTables(card);
  EXPECT_TRUE(TaskPredictor::Create(r->model).ok());
  // Without the feature rows' metrics, or turned off: 0.5, and nothing else changes.
  TrainingSet plain_data = data;
  plain_data.feature_metrics.resize(0, 0);
  plain_data.feature_success.resize(0);
  TrainOptions off = o;
  off.select_rank_kde_weight = false;
  for (auto [d, opts] : {std::pair{&plain_data, o}, std::pair{&data, off}}) {
    auto p = Train(*d, opts);
    ASSERT_TRUE(p.ok()) << p.status();
    EXPECT_EQ(p->model.rank_kde_weight, 0.5);
    EXPECT_EQ(p->report.rank_weight_objects, 0);
    EXPECT_FALSE(p->model.training_metrics.count("grouped_cv_top1_held/kde_weight_0"));
    EXPECT_EQ(p->model.rank_weights, r->model.rank_weights);
    EXPECT_EQ(p->model.metric_diagonal, r->model.metric_diagonal);
  }
  // Bad grids and feature metrics of the wrong shape are rejected, naming the value.
  TrainOptions bad_grid = o;
  bad_grid.rank_kde_weight_grid = {0.0, 1.0};
  auto e1 = Train(data, bad_grid);
  ASSERT_FALSE(e1.ok());
  EXPECT_NE(e1.status().message().find("must contain 0.5"), std::string::npos) << e1.status();
  bad_grid.rank_kde_weight_grid = {0.5, 1.5};
  auto e2 = Train(data, bad_grid);
  ASSERT_FALSE(e2.ok());
  EXPECT_NE(e2.status().message().find("rank_kde_weight_grid[1] = 1.5"), std::string::npos) << e2.status();
  TrainOptions bad_p = o;
  bad_p.rank_weight_max_p = 0.0;
  auto e4 = Train(data, bad_p);
  ASSERT_FALSE(e4.ok());
  EXPECT_NE(e4.status().message().find("rank_weight_max_p = 0"), std::string::npos) << e4.status();
  TrainingSet short_rows = data;
  short_rows.feature_metrics.conservativeResize(100, Eigen::NoChange);
  auto e3 = Train(short_rows, o);
  ASSERT_FALSE(e3.ok());
  EXPECT_NE(e3.status().message().find("feature metrics are 100 x 6"), std::string::npos) << e3.status();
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
