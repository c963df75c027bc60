#include "models/metric/lmnn.h"

#include <algorithm>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "models/metric/knn_classifier.h"
#include "models/metric/standardizer.h"
#include "tests/models/synthetic_data.h"

namespace graspd::models {
namespace {

using testing::InformativeFeatures;

double Accuracy(const Eigen::VectorXi& truth, const Eigen::VectorXi& predicted) {
  return static_cast<double>((truth.array() == predicted.array()).count()) / truth.size();
}

// Only 3 of 30 features carry the class: LMNN must weight exactly those highest and its k-NN
// must beat Euclidean k-NN on held-out data (paper 002 §2.1 feature selection, §3.2).
TEST(LmnnTest, RecoversInformativeFeaturesAndBeatsEuclideanKnn) {
  const std::vector<int> informative = {4, 17, 25};
  const auto train = InformativeFeatures(300, 30, informative, 0.9, 11);
  const auto test = InformativeFeatures(1000, 30, informative, 0.9, 12);
  auto standardizer = Standardizer::Fit(train.X);
  ASSERT_TRUE(standardizer.ok()) << standardizer.status();
  const Eigen::MatrixXd Xtr = standardizer->Transform(train.X);
  const Eigen::MatrixXd Xte = standardizer->Transform(test.X);

  auto fit = FitLmnnDiagonal(Xtr, train.y);
  ASSERT_TRUE(fit.ok()) << fit.status();
  const Eigen::VectorXd& m = fit->diagonal;
  ASSERT_EQ(m.size(), 30);
  EXPECT_TRUE((m.array() >= 0.0).all());

  std::vector<int> order(30);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return m[a] > m[b]; });
  std::vector<int> top3(order.begin(), order.begin() + 3);
  std::sort(top3.begin(), top3.end());
  EXPECT_EQ(top3, informative) << "diagonal: " << m.transpose();
  // The smallest informative weight clearly exceeds the largest noise weight.
  EXPECT_GT(m[order[2]], 1.2 * m[order[3]]) << m.transpose();

  auto lmnn_knn = KnnClassifier::Create(Xtr, train.y, m, 5);
  auto euclid_knn = KnnClassifier::Create(Xtr, train.y, Eigen::VectorXd::Ones(30), 5);
  ASSERT_TRUE(lmnn_knn.ok() && euclid_knn.ok());
  const double acc_lmnn = Accuracy(test.y, lmnn_knn->Predict(Xte).labels);
  const double acc_euclid = Accuracy(test.y, euclid_knn->Predict(Xte).labels);
  EXPECT_GT(acc_lmnn, acc_euclid + 0.02) << "LMNN " << acc_lmnn << " Euclidean " << acc_euclid;
  // Bayes accuracy with 3 dims of shift 0.9 is Phi(0.9 sqrt(3)) ~ 0.94.
  EXPECT_GT(acc_lmnn, 0.85);
}

// A column stored at a small scale (as the unstandardized histogram columns of the task
// features are) must still be learned. Plain sub-gradient steps on m move column d in
// proportion to its variance, so such a column stayed near its start m = 1 (the "LMNN
// weights barely move from 1" of the shipped models, issue 3) and the descent stalled at a
// higher loss. The descent in unit-variance coordinates learns it: its weight grows by orders
// of magnitude and its relevance m_d var_d exceeds that of the noise at the same scale.
TEST(LmnnTest, SmallScaleColumnIsLearned) {
  const std::vector<int> informative = {0, 3};
  const auto data = InformativeFeatures(200, 8, informative, 0.9, 21);
  const Eigen::MatrixXd X = Standardizer::Fit(data.X)->Transform(data.X);
  constexpr double c = 1.0 / 64.0;
  Eigen::MatrixXd Xc = X;
  Xc.col(0) *= c;  // informative, now at histogram scale (variance ~2.4e-4)
  Xc.col(5) *= c;  // noise at the same scale
  auto fit = FitLmnnDiagonal(Xc, data.y);
  ASSERT_TRUE(fit.ok()) << fit.status();
  const Eigen::VectorXd relevance = fit->diagonal.cwiseProduct((Xc.array().square().colwise().mean()).matrix().transpose());
  EXPECT_GT(fit->diagonal[0], 10.0) << fit->diagonal.transpose();
  EXPECT_GT(relevance[0], 2.0 * relevance[5]) << relevance.transpose();
  // The plain descent (the former behaviour) leaves the column near its start, at a higher
  // value of the same loss.
  LmnnOptions plain;
  plain.unit_variance_descent = false;
  auto fit_plain = FitLmnnDiagonal(Xc, data.y, plain);
  ASSERT_TRUE(fit_plain.ok());
  EXPECT_NEAR(fit_plain->diagonal[0], 1.0, 0.05);
  EXPECT_GT(fit_plain->loss_history.back(), fit->loss_history.back());
  EXPECT_EQ(fit_plain->loss_history.front(), fit->loss_history.front());  // same E at the same start
}

// A column that is constant up to float noise (1e-16) must not be rescaled to unit variance:
// its weight stays near its start instead of exploding (it was 7e30 on the zoo's tool_use data).
TEST(LmnnTest, ColumnConstantUpToRoundingKeepsAFiniteWeight) {
  const auto data = InformativeFeatures(200, 6, {0, 3}, 0.9, 22);
  Eigen::MatrixXd X = Standardizer::Fit(data.X)->Transform(data.X);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-16);
  for (int i = 0; i < X.rows(); ++i) X(i, 2) = noise(rng);
  auto fit = FitLmnnDiagonal(X, data.y);
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_TRUE(fit->diagonal.allFinite());
  EXPECT_LT(fit->diagonal[2], 10.0) << fit->diagonal.transpose();
}

TEST(LmnnTest, LossDecreasesAndSameSeedGivesIdenticalFit) {
  const auto data = InformativeFeatures(200, 12, {0, 5}, 0.8, 3);
  LmnnOptions options;
  options.seed = 7;
  options.max_impostor_pairs = 2000;  // forces the seeded subsample path
  auto a = FitLmnnDiagonal(data.X, data.y, options);
  auto b = FitLmnnDiagonal(data.X, data.y, options);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->diagonal, b->diagonal);
  EXPECT_EQ(a->loss_history, b->loss_history);
  ASSERT_GE(a->loss_history.size(), 2u);
  EXPECT_LT(a->loss_history.back(), a->loss_history.front());
}

// 4 points on a line, two classes, k = 1 target neighbour: x = {0, 1, 3, 4}, y = {0, 0, 1, 1}.
struct FourPoints {
  Eigen::MatrixXd X = (Eigen::MatrixXd(4, 1) << 0, 1, 3, 4).finished();
  Eigen::VectorXi y = (Eigen::VectorXi(4) << 0, 0, 1, 1).finished();
  LmnnOptions options = [] {
    LmnnOptions o;
    o.num_target_neighbours = 1;
    return o;
  }();
};

// LmnnLoss is the exact E of the header: the hand values of FourPoints at m = 1
// (2) and at its minimiser m = 1/3 (pull 4 x 0.5 / 3 = 2/3, every hinge at 0), and a bad m rejected.
TEST(LmnnTest, LossMatchesTheHandValues) {
  const FourPoints p;
  const Eigen::MatrixXd& X = p.X;
  const Eigen::VectorXi& y = p.y;
  const LmnnOptions& options = p.options;
  EXPECT_DOUBLE_EQ(*LmnnLoss(X, y, Eigen::VectorXd::Constant(1, 1.0), options), 2.0);
  EXPECT_NEAR(*LmnnLoss(X, y, Eigen::VectorXd::Constant(1, 1.0 / 3.0), options), 2.0 / 3.0, 1e-12);
  // m = 0.1: pull 0.2; hinges 1 + 0.1 - 0.4 = 0.7 for (1,0,2) and (2,3,1), 1 + 0.1 - 0.9 = 0.2 for
  // (0,1,2), (1,0,3), (2,3,0), (3,2,1); mu = 0.5 -> 0.2 + 0.5 (1.4 + 0.8) = 1.3.
  EXPECT_NEAR(*LmnnLoss(X, y, Eigen::VectorXd::Constant(1, 0.1), options), 1.3, 1e-12);
  const auto bad = LmnnLoss(X, y, Eigen::VectorXd::Constant(1, -1.0), options);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("m has 1 entries"), std::string::npos) << bad.status();
}

// With more candidate impostor pairs than max_impostor_pairs, every refresh draws a new subset,
// whose loss estimate differs from the last one's. The descent must compare a step with the
// current point under the same subset: compared with the old subset's value, the first redraw
// that raised the estimate blocked every step, and the fit stopped (on 1,869 cap rows at
// E = 19,274 from 23,958; the same descent with the comparison fixed reaches 9,951). Here a
// subset of 80 % of the pairs must reach nearly the exact fit's loss, measured exactly.
TEST(LmnnTest, SubsampledFitReachesTheExactFitsLoss) {
  const auto data = InformativeFeatures(300, 12, {0, 5}, 0.8, 3);
  LmnnOptions exact;
  auto full = FitLmnnDiagonal(data.X, data.y, exact);
  ASSERT_TRUE(full.ok()) << full.status();
  ASSERT_GT(full->active_triplets, 0);
  EXPECT_FALSE(full->subsampled);
  const double e_euclid = *LmnnLoss(data.X, data.y, Eigen::VectorXd::Ones(12));
  const double e_full = *LmnnLoss(data.X, data.y, full->diagonal);
  ASSERT_LT(e_full, 0.8 * e_euclid);
  for (const std::int64_t max_pairs : {8000, 4000}) {
    LmnnOptions options;
    options.max_impostor_pairs = max_pairs;
    options.seed = 5;
    auto sub = FitLmnnDiagonal(data.X, data.y, options);
    ASSERT_TRUE(sub.ok()) << sub.status();
    EXPECT_TRUE(sub->subsampled) << max_pairs;
    const double e_sub = *LmnnLoss(data.X, data.y, sub->diagonal);
    EXPECT_LT(e_sub - e_full, 0.1 * (e_euclid - e_full))
        << "max pairs " << max_pairs << ": E " << e_sub << " (exact fit " << e_full << ", Euclidean " << e_euclid
        << "), " << sub->iterations << " steps, " << sub->refreshes << " refreshes";
  }
}

TEST(LmnnTest, LossHistoryStartsAtTheEuclideanLossComputedByHand) {
  // 4 points on a line, two classes, k = 1: targets 0<->1 and 2<->3.
  //   x = {0, 1, 3, 4}, y = {0, 0, 1, 1}; m = 1:
  //   pull: (1-mu) * (1 + 1 + 1 + 1) = 2 (mu = 0.5)
  //   hinge for i=1, j=0, l=2: 1 + d(1,0) - d(1,2) = 1 + 1 - 4 = -2 -> inactive; all others
  //   are farther, so E(1) = 2.
  const FourPoints p;
  const Eigen::MatrixXd& X = p.X;
  const Eigen::VectorXi& y = p.y;
  const LmnnOptions& options = p.options;
  auto fit = FitLmnnDiagonal(X, y, options);
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_DOUBLE_EQ(fit->loss_history.front(), 2.0);
  // Minimizer: shrink m until the margin binds, 1 + m*1 - m*4 = 0 -> m = 1/3;
  // below it E(m) = 4(1-mu)m + hinges rising; E is minimized at m = 1/3 exactly? Pull slope
  // is 4 * 0.5 = 2; the hinges of (1,0,2) and (2,3,1) have slope -3 * 0.5 each for m < 1/3,
  // so E decreases up to m = 1/3 and increases after: m* = 1/3.
  EXPECT_NEAR(fit->diagonal[0], 1.0 / 3.0, 1e-3);
}

// Three classes (labels 0, 10, 20) told apart by sign patterns on dimensions {2, 7, 13} of 30.
testing::LabelledData ThreeClasses(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double pattern[3][3] = {{1, 1, 1}, {-1, -1, 1}, {1, -1, -1}};
  const int informative[3] = {2, 7, 13};
  testing::LabelledData data;
  data.X.resize(n, 30);
  data.y.resize(n);
  for (int i = 0; i < n; ++i) {
    const int c = i % 3;
    data.y[i] = 10 * c;
    for (int d = 0; d < 30; ++d) data.X(i, d) = normal(rng);
    for (int t = 0; t < 3; ++t) data.X(i, informative[t]) += 0.9 * pattern[c][t];
  }
  return data;
}

TEST(LmnnTest, MultiClassLabels) {
  const auto train = ThreeClasses(300, 21);
  const auto test = ThreeClasses(900, 22);
  auto fit = FitLmnnDiagonal(train.X, train.y);
  ASSERT_TRUE(fit.ok()) << fit.status();
  const Eigen::VectorXd& m = fit->diagonal;
  std::vector<int> order(30);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return m[a] > m[b]; });
  std::vector<int> top3(order.begin(), order.begin() + 3);
  std::sort(top3.begin(), top3.end());
  EXPECT_EQ(top3, (std::vector<int>{2, 7, 13})) << m.transpose();
  auto lmnn_knn = KnnClassifier::Create(train.X, train.y, m, 5);
  auto euclid_knn = KnnClassifier::Create(train.X, train.y, Eigen::VectorXd::Ones(30), 5);
  ASSERT_TRUE(lmnn_knn.ok() && euclid_knn.ok());
  const KnnPrediction p = lmnn_knn->Predict(test.X);
  EXPECT_EQ(p.votes.cols(), 3);
  EXPECT_GT(Accuracy(test.y, p.labels), Accuracy(test.y, euclid_knn->Predict(test.X).labels) + 0.02);
}

TEST(LmnnTest, LossIsMonotoneAndMultiPassKeepsLowering) {
  const auto data = InformativeFeatures(200, 20, {1, 9}, 0.8, 5);
  LmnnOptions options;
  options.passes = 3;
  auto fit = FitLmnnDiagonal(data.X, data.y, options);
  ASSERT_TRUE(fit.ok());
  // Within a pass every recorded loss is exact and accepted only if lower; a new pass (new
  // targets) starts a new, separately decreasing run.
  int increases = 0;
  for (std::size_t i = 1; i < fit->loss_history.size(); ++i) {
    increases += fit->loss_history[i] >= fit->loss_history[i - 1];
  }
  EXPECT_LE(increases, options.passes - 1);
  EXPECT_TRUE(fit->converged);
}

TEST(LmnnTest, RejectsSingleClassAndBadOptions) {
  Eigen::MatrixXd X = Eigen::MatrixXd::Random(10, 3);
  Eigen::VectorXi y = Eigen::VectorXi::Ones(10);
  EXPECT_EQ(FitLmnnDiagonal(X, y).status().code(), absl::StatusCode::kInvalidArgument);
  y[0] = 0;
  LmnnOptions bad;
  bad.mu = 1.5;
  EXPECT_EQ(FitLmnnDiagonal(X, y, bad).status().code(), absl::StatusCode::kInvalidArgument);
}

// Rows of `groups` objects (`per_group` rows each, labels alternating). Column 0 separates the
// labels within every object (by 1, noise 0.1) around an offset of its own (sd 3): perfect on a
// known object, close to useless on a new one. Column 1 carries the label the same way on every
// object, with more noise; column 2 is noise. The paper's LMNN (whose targets and impostors lie
// mostly on the row's own object) must favour column 0, cross-object LMNN column 1.
struct GroupedSet {
  Eigen::MatrixXd X;
  Eigen::VectorXi y, groups;
};
GroupedSet ObjectSpecificCue(int groups, int per_group, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  GroupedSet s;
  const int n = groups * per_group;
  s.X.resize(n, 3);
  s.y.resize(n);
  s.groups.resize(n);
  for (int g = 0; g < groups; ++g) {
    const double offset = 3.0 * noise(rng);
    for (int r = 0; r < per_group; ++r) {
      const int i = g * per_group + r;
      const double c = r % 2 == 0 ? 1.0 : -1.0;
      s.y[i] = r % 2;
      s.groups[i] = g;
      s.X(i, 0) = offset + 0.5 * c + 0.1 * noise(rng);
      s.X(i, 1) = c + 0.6 * noise(rng);
      s.X(i, 2) = noise(rng);
    }
  }
  return s;
}

TEST(LmnnCrossGroupTest, LearnsTheCueThatHoldsAcrossObjects) {
  const GroupedSet train = ObjectSpecificCue(10, 20, 5);
  const GroupedSet test = ObjectSpecificCue(10, 20, 6);
  auto standardizer = Standardizer::Fit(train.X);
  ASSERT_TRUE(standardizer.ok()) << standardizer.status();
  const Eigen::MatrixXd Xtr = standardizer->Transform(train.X);
  const Eigen::MatrixXd Xte = standardizer->Transform(test.X);
  auto paper = FitLmnnDiagonal(Xtr, train.y);
  auto cross = FitLmnnDiagonal(Xtr, train.y, {}, train.groups);
  ASSERT_TRUE(paper.ok()) << paper.status();
  ASSERT_TRUE(cross.ok()) << cross.status();
  const Eigen::VectorXd& mp = paper->diagonal;
  const Eigen::VectorXd& mc = cross->diagonal;
  EXPECT_GT(mp[0], mp[1]) << mp.transpose();  // the paper's pairs reward the object-specific cue
  EXPECT_GT(mc[1], mc[0]) << mc.transpose();  // cross-object pairs the one that transfers
  // On new objects (test set: other offsets) the cross-object metric's 5-NN is at least as good.
  auto knn_paper = KnnClassifier::Create(Xtr, train.y, mp, 5);
  auto knn_cross = KnnClassifier::Create(Xtr, train.y, mc, 5);
  ASSERT_TRUE(knn_paper.ok() && knn_cross.ok());
  const double acc_paper = Accuracy(test.y, knn_paper->Predict(Xte).labels);
  const double acc_cross = Accuracy(test.y, knn_cross->Predict(Xte).labels);
  EXPECT_GE(acc_cross, acc_paper) << acc_cross << " vs " << acc_paper;
}

TEST(LmnnCrossGroupTest, OneRowPerGroupIsThePapersFitAndBadGroupsAreRejected) {
  const auto data = testing::InformativeFeatures(120, 8, {1, 5}, 0.9, 3);
  Eigen::VectorXi singletons(120);
  std::iota(singletons.data(), singletons.data() + 120, 0);
  auto paper = FitLmnnDiagonal(data.X, data.y);
  auto cross = FitLmnnDiagonal(data.X, data.y, {}, singletons);
  ASSERT_TRUE(paper.ok() && cross.ok());
  EXPECT_EQ(paper->diagonal, cross->diagonal);  // every pair joins two groups: nothing is dropped
  EXPECT_EQ(paper->loss_history, cross->loss_history);
  // All rows in one group: no cross-group pair, so E = 0 and the metric stays Euclidean.
  auto one = FitLmnnDiagonal(data.X, data.y, {}, Eigen::VectorXi::Zero(120));
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one->diagonal, Eigen::VectorXd::Ones(8));
  auto bad = FitLmnnDiagonal(data.X, data.y, {}, Eigen::VectorXi::Zero(7));
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("7 group ids"), std::string::npos) << bad.status();
}

TEST(LmnnShrinkageTest, InterpolatesBetweenLearnedAndEuclideanAtEqualSpread) {
  Eigen::MatrixXd X(4, 3);
  X << 0, 0, 0.00, 1, 2, 0.01, 2, 0, 0.03, 3, 2, 0.02;
  const Eigen::VectorXd m = (Eigen::VectorXd(3) << 0.5, 0.0, 900.0).finished();
  EXPECT_EQ(ShrinkTowardEuclidean(m, X, 0.0), m);  // lambda 0: the learned diagonal itself
  EXPECT_EQ(ShrinkTowardEuclidean(m, X, 1.0), Eigen::VectorXd::Ones(3));
  const Eigen::VectorXd half = ShrinkTowardEuclidean(m, X, 0.5);
  // The scaled learned part has the Euclidean spread: sum_d w_d var_d is the same for both ends.
  const Eigen::RowVectorXd mean = X.colwise().mean();
  const Eigen::VectorXd var = ((X.rowwise() - mean).array().square().colwise().sum() / 3.0).transpose();
  const Eigen::VectorXd scaled = 2.0 * (half - 0.5 * Eigen::VectorXd::Ones(3));
  EXPECT_NEAR(scaled.dot(var), var.sum(), 1e-12);
  EXPECT_NEAR(half[1], 0.5, 1e-15);  // a zero weight moves to lambda
  EXPECT_EQ(ShrinkTowardEuclidean(Eigen::VectorXd::Zero(3), X, 0.5), Eigen::VectorXd::Ones(3));  // degenerate m
}

}  // namespace
}  // namespace graspd::models
