// Held-out-by-instance evaluation: LMNN vs Euclidean k-NN on group splits (002 §3.2) and GP AUC
// per t-test / PCA variant (003 §V.B, §V.C).

#include "models/eval/heldout_evaluation.h"

#include <random>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "models/eval/split_rows.h"
#include "models/metric/standardizer.h"
#include "models/stats/welch_t_test.h"

namespace graspd::models {
namespace {

using ::testing::HasSubstr;

struct GroupedData {
  Eigen::MatrixXd X;
  Eigen::VectorXi labels;
  Eigen::VectorXi groups;
};

// Objects whose grasps share a nuisance signature: `num_groups` groups of `rows_per_group` rows.
// Columns 1..4 are the group's offset (N(0, 3^2) per group) + N(0, 0.3^2): they identify the
// object and nothing else. Each object has a majority label (alternating by group) that 85 % of
// its rows carry; column 0 is weakly informative for every object (label ? +0.5 : -0.5) +
// N(0, 1); column 5 is noise. A k-NN that may see other grasps of the same object reads the
// majority off its neighbours (~85 %); on unseen objects only column 0 helps.
GroupedData NuisanceGroups(int num_groups, int rows_per_group, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = num_groups * rows_per_group;
  GroupedData d;
  d.X.resize(n, 6);
  d.labels.resize(n);
  d.groups.resize(n);
  for (int g = 0; g < num_groups; ++g) {
    Eigen::Vector4d offset;
    for (int j = 0; j < 4; ++j) offset[j] = 3.0 * normal(rng);
    for (int r = 0; r < rows_per_group; ++r) {
      const int i = g * rows_per_group + r;
      d.groups[i] = 1000 + g;
      d.labels[i] = u(rng) < 0.85 ? g % 2 : 1 - g % 2;
      d.X(i, 0) = (d.labels[i] ? 0.5 : -0.5) + normal(rng);
      for (int j = 0; j < 4; ++j) d.X(i, 1 + j) = offset[j] + 0.3 * normal(rng);
      d.X(i, 5) = normal(rng);
    }
  }
  return d;
}

TEST(HeldOutKnnTest, RowRandomSplitsOverestimateAccuracyOnUnseenObjects) {
  const GroupedData d = NuisanceGroups(24, 12, 11);
  HeldOutKnnOptions held_out;
  held_out.splits.num_splits = 10;
  auto by_object = CompareKnnHeldOut(d.X, d.labels, d.groups, held_out);
  ASSERT_TRUE(by_object.ok()) << by_object.status();
  KnnComparisonOptions by_row;
  by_row.splits.num_splits = 10;
  auto rows = CompareLmnnWithEuclideanKnn(d.X, d.labels, by_row);
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(by_object->lmnn_accuracy.size(), 10u);
  ASSERT_EQ(by_object->euclidean_accuracy.size(), 10u);
  // Same-object neighbours inflate the row-split figure for both metrics.
  EXPECT_GT(rows->euclidean_mean, 0.7);
  EXPECT_GT(rows->euclidean_mean, by_object->euclidean_mean + 0.1)
      << "rows " << rows->euclidean_mean << " objects " << by_object->euclidean_mean;
  EXPECT_GT(rows->lmnn_mean, by_object->lmnn_mean + 0.1)
      << "rows " << rows->lmnn_mean << " objects " << by_object->lmnn_mean;
  EXPECT_LT(by_object->euclidean_mean, 0.7);
  // Pooled confusion covers every held-out row of every split.
  int pooled = 0;
  auto splits = RepeatedGroupSplits(d.groups, d.labels, held_out.splits);
  ASSERT_TRUE(splits.ok());
  for (const TrainTestSplit& s : *splits) pooled += static_cast<int>(s.test.size());
  EXPECT_EQ(by_object->lmnn_confusion.counts.sum(), pooled);
  EXPECT_EQ(by_object->weight_mean.size(), 6);
}

TEST(HeldOutKnnTest, DeterministicAndSameAsKnnOnGroupSplits) {
  const GroupedData d = NuisanceGroups(12, 10, 4);
  HeldOutKnnOptions options;
  options.splits.num_splits = 3;
  options.splits.seed = 9;
  auto a = CompareKnnHeldOut(d.X, d.labels, d.groups, options);
  auto b = CompareKnnHeldOut(d.X, d.labels, d.groups, options);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->lmnn_accuracy, b->lmnn_accuracy);
  EXPECT_EQ(a->euclidean_accuracy, b->euclidean_accuracy);
  EXPECT_EQ(a->weight_mean, b->weight_mean);
  auto splits = RepeatedGroupSplits(d.groups, d.labels, options.splits);
  ASSERT_TRUE(splits.ok());
  auto direct = CompareKnnOnSplits(d.X, d.labels, *splits, options.lmnn, options.k, options.histogram_mask);
  ASSERT_TRUE(direct.ok());
  EXPECT_EQ(a->lmnn_accuracy, direct->lmnn_accuracy);
  EXPECT_EQ(a->euclidean_accuracy, direct->euclidean_accuracy);
}

// Workers take splits in any order; the result is read back in split order, so it must not
// depend on the thread count, and a progress callback hears each split finish exactly once.
TEST(HeldOutKnnTest, ThreadCountDoesNotChangeTheResult) {
  const GroupedData d = NuisanceGroups(12, 10, 5);
  HeldOutKnnOptions options;
  options.splits.num_splits = 7;
  options.splits.seed = 3;
  options.lmnn_shrinkage = 0.4;
  options.lmnn_cross_group = true;
  options.threads = 1;
  int serial_calls = 0;
  options.lmnn.progress = [&](double) { ++serial_calls; };
  auto serial = CompareKnnHeldOut(d.X, d.labels, d.groups, options);
  ASSERT_TRUE(serial.ok()) << serial.status();
  EXPECT_GT(serial_calls, 7);  // per descent step
  for (int threads : {2, 3, 16}) {
    options.threads = threads;
    std::vector<double> heard;
    options.lmnn.progress = [&](double f) { heard.push_back(f); };
    auto parallel = CompareKnnHeldOut(d.X, d.labels, d.groups, options);
    ASSERT_TRUE(parallel.ok()) << parallel.status();
    EXPECT_EQ(parallel->lmnn_accuracy, serial->lmnn_accuracy) << threads << " threads";
    EXPECT_EQ(parallel->euclidean_accuracy, serial->euclidean_accuracy) << threads << " threads";
    EXPECT_EQ(parallel->shrunk_accuracy, serial->shrunk_accuracy) << threads << " threads";
    EXPECT_EQ(parallel->weight_mean, serial->weight_mean) << threads << " threads";
    EXPECT_EQ(parallel->weight_sd, serial->weight_sd) << threads << " threads";
    EXPECT_EQ(parallel->lmnn_confusion.counts, serial->lmnn_confusion.counts) << threads << " threads";
    EXPECT_EQ(heard, std::vector<double>(7, 1.0)) << threads << " threads";
  }
  options.threads = -1;
  auto negative = CompareKnnHeldOut(d.X, d.labels, d.groups, options);
  EXPECT_EQ(negative.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(negative.status().message()), HasSubstr("threads = -1"));
}

TEST(HeldOutKnnTest, BadInputIsInvalidArgumentNamingTheValue) {
  const GroupedData d = NuisanceGroups(6, 10, 2);
  auto mismatch = CompareKnnHeldOut(d.X, d.labels, d.groups.head(50), {});
  EXPECT_EQ(mismatch.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(mismatch.status().message()), HasSubstr("60 feature rows, 60 labels, 50 group ids"));
  HeldOutKnnOptions options;
  options.splits.train_fraction = 1.5;
  auto bad = CompareKnnHeldOut(d.X, d.labels, d.groups, options);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("train_fraction = 1.5"));
  // Given splits with an index outside the data.
  auto outside = CompareKnnOnSplits(d.X, d.labels, {TrainTestSplit{{0, 1, 2, 3, 4, 5}, {60}}}, {}, 1, {});
  EXPECT_EQ(outside.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(outside.status().message()), HasSubstr("row index 60"));
}

struct GroupedMetrics {
  Eigen::MatrixXd metrics;
  Eigen::VectorXi success;
  Eigen::VectorXi groups;
};

// 20 objects x 15 grasps, M = 5 metrics. success = [m_2 + 0.2 N(0, 1) + object offset > 0] with
// m_2 ~ N(0, 1) (the one informative metric). Metrics 0, 1, 3, 4 are one shared latent factor
// z ~ N(0, 1) (independent of success) at scales 50, 1, 3, 0.2 plus 0.3 N(0, 1): strongly
// correlated, so after standardization the first principal component of all five metrics is z
// and carries no information about success.
GroupedMetrics OneInformativeMetric(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int G = 20, R = 15, n = G * R;
  const double scale[5] = {50.0, 1.0, 0.0, 3.0, 0.2};
  GroupedMetrics d;
  d.metrics.resize(n, 5);
  d.success.resize(n);
  d.groups.resize(n);
  for (int g = 0; g < G; ++g) {
    const double object_offset = 0.3 * normal(rng);
    for (int r = 0; r < R; ++r) {
      const int i = g * R + r;
      d.groups[i] = 7 * g + 3;
      const double z = normal(rng);
      for (int j : {0, 1, 3, 4}) d.metrics(i, j) = scale[j] * (z + 0.3 * normal(rng));
      d.metrics(i, 2) = normal(rng);
      d.success[i] = d.metrics(i, 2) + 0.2 * normal(rng) + object_offset > 0.0 ? 1 : 0;
    }
  }
  return d;
}

HeldOutGpOptions FastGpOptions(int num_splits) {
  HeldOutGpOptions o;
  o.splits.num_splits = num_splits;
  o.splits.seed = 5;
  o.gp.restarts = 2;
  o.gp.screen_starts = 4;
  o.gp.max_lbfgs_iterations = 30;
  return o;
}

TEST(HeldOutGpTest, TTestPicksTheInformativeMetricAndFirstPcOfAllMetricsIsUninformative) {
  const GroupedMetrics d = OneInformativeMetric(21);
  HeldOutGpOptions options = FastGpOptions(3);
  options.variants = {{true, 1, 1}, {false, 0, 1}, {true, 3, 2}};
  auto results = EvaluateGpHeldOut(d.metrics, d.success, d.groups, options);
  ASSERT_TRUE(results.ok()) << results.status();
  ASSERT_EQ(results->size(), 3u);
  const GpVariantResult& ttest = (*results)[0];
  const GpVariantResult& all_pc1 = (*results)[1];
  ASSERT_EQ(ttest.auc.size(), 3u);
  ASSERT_EQ(ttest.selected_per_split.size(), 3u);
  for (const std::vector<int>& sel : ttest.selected_per_split) EXPECT_EQ(sel, std::vector<int>{2});
  for (double auc : ttest.auc) EXPECT_GT(auc, 0.9);
  EXPECT_GT(ttest.auc_mean, 0.9);
  EXPECT_GT(ttest.true_positive_rate, 0.75);
  EXPECT_LT(ttest.false_positive_rate, 0.25);
  // Selection of an uninformative direction (PC1 of all metrics = the shared noise factor).
  EXPECT_NEAR(all_pc1.auc_mean, 0.5, 0.12) << "per split " << all_pc1.auc[0] << " " << all_pc1.auc[1];
  EXPECT_EQ(all_pc1.variant.num_selected, 5);  // no selection = all M
  EXPECT_EQ(all_pc1.selected_per_split[0], (std::vector<int>{0, 1, 2, 3, 4}));
  // Three selected metrics start with the informative one.
  for (const std::vector<int>& sel : (*results)[2].selected_per_split) {
    ASSERT_EQ(sel.size(), 3u);
    EXPECT_EQ(sel[0], 2);
  }
  // Pooled ROC runs from (0, 0) to (1, 1) and its area matches the per-split AUCs roughly.
  ASSERT_GE(ttest.roc.size(), 3u);
  EXPECT_EQ(ttest.roc.front().false_positive_rate, 0.0);
  EXPECT_EQ(ttest.roc.back().true_positive_rate, 1.0);
  EXPECT_GT(AreaUnderCurve(ttest.roc), 0.9);
  EXPECT_GT(ttest.fit_seconds, 0.0);
}

TEST(HeldOutGpTest, SelectionUsesTheTrainingObjectsOnly) {
  const GroupedMetrics d = OneInformativeMetric(33);
  HeldOutGpOptions options = FastGpOptions(3);
  options.variants = {{true, 4, 1}};
  auto results = EvaluateGpHeldOut(d.metrics, d.success, d.groups, options);
  ASSERT_TRUE(results.ok()) << results.status();
  auto splits = RepeatedGroupSplits(d.groups, d.success, options.splits);
  ASSERT_TRUE(splits.ok());
  for (std::size_t s = 0; s < splits->size(); ++s) {
    const TrainTestSplit& split = (*splits)[s];
    auto tests = WelchTTestPerColumn(SelectRows(d.metrics, split.train), SelectEntries(d.success, split.train));
    ASSERT_TRUE(tests.ok());
    EXPECT_EQ((*results)[0].selected_per_split[s], SelectSmallestP(*tests, 4)) << "split " << s;
  }
}

TEST(HeldOutGpTest, IdenticalNumbersAcrossRunsWithSubsetAndDefaultVariants) {
  const GroupedMetrics d = OneInformativeMetric(8);
  HeldOutGpOptions options = FastGpOptions(2);
  options.gp_max_points = 100;  // the seeded GP subset path (training parts have ~240 rows)
  options.variants = {{true, 2, 2}, {false, 0, 3}};
  auto a = EvaluateGpHeldOut(d.metrics, d.success, d.groups, options);
  auto b = EvaluateGpHeldOut(d.metrics, d.success, d.groups, options);
  ASSERT_TRUE(a.ok() && b.ok()) << a.status() << b.status();
  ASSERT_EQ(a->size(), b->size());
  for (std::size_t v = 0; v < a->size(); ++v) {
    EXPECT_EQ((*a)[v].auc, (*b)[v].auc);
    EXPECT_EQ((*a)[v].selected_per_split, (*b)[v].selected_per_split);
    ASSERT_EQ((*a)[v].roc.size(), (*b)[v].roc.size());
    for (std::size_t p = 0; p < (*a)[v].roc.size(); ++p) {
      EXPECT_EQ((*a)[v].roc[p].threshold, (*b)[v].roc[p].threshold);
      EXPECT_EQ((*a)[v].roc[p].true_positive_rate, (*b)[v].roc[p].true_positive_rate);
    }
  }
  // Default set: t-test (3) x PCA 1..3, then all M x PCA 1..M.
  const std::vector<GpVariant> defaults = DefaultGpVariants(12);
  ASSERT_EQ(defaults.size(), 15u);
  EXPECT_TRUE(defaults[2].ttest_selection);
  EXPECT_EQ(defaults[2].num_selected, 3);
  EXPECT_EQ(defaults[2].num_components, 3);
  EXPECT_FALSE(defaults[3].ttest_selection);
  EXPECT_EQ(defaults[14].num_selected, 12);
  EXPECT_EQ(defaults[14].num_components, 12);
  EXPECT_EQ(DefaultGpVariants(2).size(), 4u);
}

TEST(HeldOutGpTest, BadInputIsInvalidArgumentNamingTheValue) {
  const GroupedMetrics d = OneInformativeMetric(1);
  const HeldOutGpOptions options = FastGpOptions(2);
  const auto message = [](const absl::StatusOr<std::vector<GpVariantResult>>& r) {
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    return std::string(r.status().message());
  };
  EXPECT_THAT(message(EvaluateGpHeldOut(d.metrics, d.success.head(299), d.groups, options)),
              HasSubstr("300 metric rows, 299 success labels, 300 group ids"));
  Eigen::VectorXi three = d.success;
  three[17] = 3;
  EXPECT_THAT(message(EvaluateGpHeldOut(d.metrics, three, d.groups, options)), HasSubstr("row 17 is 3"));
  Eigen::MatrixXd nan = d.metrics;
  nan(4, 1) = std::nan("");
  EXPECT_THAT(message(EvaluateGpHeldOut(nan, d.success, d.groups, options)), HasSubstr("(row 4, column 1)"));
  HeldOutGpOptions o = options;
  o.variants = {{true, 3, 4}};
  EXPECT_THAT(message(EvaluateGpHeldOut(d.metrics, d.success, d.groups, o)), HasSubstr("num_components = 4"));
  o.variants = {{true, 6, 1}};
  EXPECT_THAT(message(EvaluateGpHeldOut(d.metrics, d.success, d.groups, o)), HasSubstr("num_selected = 6"));
  o = options;
  o.gp_max_points = -1;
  EXPECT_THAT(message(EvaluateGpHeldOut(d.metrics, d.success, d.groups, o)), HasSubstr("gp_max_points = -1"));
  o = options;
  o.splits.num_splits = 0;
  EXPECT_THAT(message(EvaluateGpHeldOut(d.metrics, d.success, d.groups, o)), HasSubstr("num_splits = 0"));
}

}  // namespace
}  // namespace graspd::models
