#include <set>

#include <gtest/gtest.h>

#include "models/eval/confusion_matrix.h"
#include "models/eval/knn_comparison.h"
#include "models/eval/random_splits.h"
#include "models/eval/roc.h"
#include "tests/models/synthetic_data.h"

namespace graspd::models {
namespace {

TEST(RocTest, AucMatchesMannWhitneyOnTinyExampleWithTies) {
  // scores / labels: positives {0.9, 0.6, 0.6}, negatives {0.7, 0.6, 0.2}.
  // Pairs (pos > neg) count 1, ties 1/2: 0.9 beats all 3; each 0.6 beats 0.2, ties 0.6, loses
  // to 0.7 -> 1.5 each. AUC = (3 + 1.5 + 1.5) / 9 = 2/3.
  Eigen::VectorXd s(6);
  s << 0.9, 0.7, 0.6, 0.6, 0.6, 0.2;
  Eigen::VectorXi y(6);
  y << 1, 0, 1, 1, 0, 0;
  auto mw = MannWhitneyAuc(s, y);
  auto curve = RocCurve(s, y);
  ASSERT_TRUE(mw.ok() && curve.ok());
  EXPECT_NEAR(*mw, 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(AreaUnderCurve(*curve), 2.0 / 3.0, 1e-15);
  // Points: (0,0), after 0.9: (0, 1/3), after 0.7: (1/3, 1/3), after 0.6 group: (2/3, 1), (1, 1).
  ASSERT_EQ(curve->size(), 5u);
  EXPECT_DOUBLE_EQ((*curve)[1].true_positive_rate, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ((*curve)[3].false_positive_rate, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ((*curve)[3].true_positive_rate, 1.0);
  EXPECT_DOUBLE_EQ(curve->back().false_positive_rate, 1.0);
  // Perfect ranking and reversed ranking.
  Eigen::VectorXi y2(6);
  y2 << 1, 1, 0, 0, 0, 0;
  Eigen::VectorXd s2(6);
  s2 << 6, 5, 4, 3, 2, 1;
  EXPECT_DOUBLE_EQ(*MannWhitneyAuc(s2, y2), 1.0);
  EXPECT_DOUBLE_EQ(*MannWhitneyAuc(-s2, y2), 0.0);
  EXPECT_FALSE(RocCurve(s2, Eigen::VectorXi::Zero(6)).ok());
}

// Object A: positives 0.9, 0.7, negative 0.8; object B: positive 0.2, negatives 0.1, 0.3.
// Within A one of 2 pairs is ordered right, within B one of 2: 2 / 4. Pooled, the positives
// beat 3, 2 and 1 of the 3 negatives: 6 / 9, credit for A scoring higher than B.
TEST(RocTest, StratifiedAucCountsPairsWithinAStratumOnly) {
  Eigen::VectorXd s(6);
  s << 0.9, 0.7, 0.8, 0.2, 0.1, 0.3;
  Eigen::VectorXi y(6);
  y << 1, 1, 0, 1, 0, 0;
  const std::vector<int> object = {0, 0, 0, 1, 1, 1};
  EXPECT_NEAR(*MannWhitneyAuc(s, y), 6.0 / 9.0, 1e-15);
  absl::StatusOr<double> within = StratifiedMannWhitneyAuc(s, y, object);
  ASSERT_TRUE(within.ok()) << within.status();
  EXPECT_NEAR(*within, 0.5, 1e-15);
  // One stratum: the plain AUC. A stratum of one class adds nothing; a tie counts half.
  EXPECT_NEAR(*StratifiedMannWhitneyAuc(s, y, std::vector<int>(6, 7)), 6.0 / 9.0, 1e-15);
  Eigen::VectorXd t(5);
  t << 0.5, 0.5, 0.1, 0.9, 0.9;
  Eigen::VectorXi z(5);
  z << 1, 0, 1, 1, 1;
  EXPECT_NEAR(*StratifiedMannWhitneyAuc(t, z, {0, 0, 1, 2, 2}), 0.5, 1e-15);
  EXPECT_FALSE(StratifiedMannWhitneyAuc(t, z, {0, 1, 2, 3, 4}).ok());  // no stratum has both
  EXPECT_FALSE(StratifiedMannWhitneyAuc(t, z, {0, 0}).ok());           // sizes
}

TEST(ConfusionMatrixTest, MultiClassCounts) {
  Eigen::VectorXi truth(6), pred(6);
  truth << 0, 0, 1, 2, 2, 2;
  pred << 0, 1, 1, 2, 0, 2;
  auto cm = ComputeConfusionMatrix(truth, pred);
  ASSERT_TRUE(cm.ok());
  EXPECT_EQ(cm->classes, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(cm->counts(0, 0), 1);
  EXPECT_EQ(cm->counts(0, 1), 1);
  EXPECT_EQ(cm->counts(2, 0), 1);
  EXPECT_EQ(cm->counts(2, 2), 2);
  EXPECT_EQ(cm->counts.sum(), 6);
  EXPECT_DOUBLE_EQ(cm->Accuracy(), 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(*Accuracy(truth, pred), 4.0 / 6.0);
  EXPECT_FALSE(Accuracy(truth, pred.head(3)).ok());
}

TEST(RandomSplitsTest, SeventyThirtyWithClassFloorAndSeedDeterminism) {
  Eigen::VectorXi y(50);
  for (int i = 0; i < 50; ++i) y[i] = i < 15 ? 1 : 0;  // 30% positives
  SplitOptions options;
  options.num_splits = 30;
  options.seed = 5;
  auto a = RepeatedRandomSplits(y, options);
  auto b = RepeatedRandomSplits(y, options);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), 30u);
  std::set<std::vector<int>> distinct;
  for (std::size_t s = 0; s < a->size(); ++s) {
    const TrainTestSplit& split = (*a)[s];
    EXPECT_EQ(split.train, (*b)[s].train);
    EXPECT_EQ(split.train.size(), 35u);
    EXPECT_EQ(split.test.size(), 15u);
    std::set<int> all(split.train.begin(), split.train.end());
    all.insert(split.test.begin(), split.test.end());
    EXPECT_EQ(all.size(), 50u);  // a partition
    int pos_train = 0, pos_test = 0;
    for (int i : split.train) pos_train += y[i];
    for (int i : split.test) pos_test += y[i];
    EXPECT_GE(pos_train, 0.25 * 35);
    EXPECT_GE(35 - pos_train, 0.25 * 35);
    EXPECT_GE(pos_test, 0.25 * 15);
    EXPECT_GE(15 - pos_test, 0.25 * 15);
    distinct.insert(split.train);
  }
  EXPECT_GT(distinct.size(), 25u);
  // 10% positives cannot reach a 25% floor.
  for (int i = 0; i < 50; ++i) y[i] = i < 5 ? 1 : 0;
  EXPECT_EQ(RepeatedRandomSplits(y, options).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(KnnComparisonTest, LmnnBeatsEuclideanOnAverage) {
  const auto data = testing::InformativeFeatures(240, 20, {3, 11}, 1.0, 17);
  KnnComparisonOptions options;
  options.splits.num_splits = 5;
  auto cmp = CompareLmnnWithEuclideanKnn(data.X, data.y, options);
  ASSERT_TRUE(cmp.ok()) << cmp.status();
  ASSERT_EQ(cmp->lmnn_accuracy.size(), 5u);
  EXPECT_GT(cmp->lmnn_mean, cmp->euclidean_mean);
  ASSERT_EQ(cmp->weight_mean.size(), 20);
  // Informative features carry the largest mean weights (Fig. 7 analysis).
  int idx = 0;
  cmp->weight_mean.maxCoeff(&idx);
  EXPECT_TRUE(idx == 3 || idx == 11) << cmp->weight_mean.transpose();
  EXPECT_TRUE((cmp->weight_sd.array() >= 0.0).all());
}

}  // namespace
}  // namespace graspd::models
