#include "models/stats/pairwise_ranker.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "models/eval/roc.h"

namespace graspd::models {
namespace {

TEST(PairwiseRankerTest, OnePairMatchesTheStationaryPointOfTheOneDimensionalLoss) {
  // One group: a positive at x = a, a negative at 0. mean_g = a / 2, pooled within-group
  // sd = sqrt(2 (a/2)^2 / (2 - 1)) = a / sqrt(2), so d = sqrt(2) whatever a is, and
  // L(w) = log(1 + exp(-sqrt(2) w)) + l2 w^2 / 2 is stationary where sqrt(2) sigma(-sqrt(2) w) = l2 w.
  const double l2 = 0.05;
  const auto g = [&](double w) { return std::sqrt(2.0) / (1.0 + std::exp(std::sqrt(2.0) * w)) - l2 * w; };
  double lo = 0.0, hi = 100.0;  // g(0) > 0 > g(100); bisection to double precision
  for (int i = 0; i < 200; ++i) (g(0.5 * (lo + hi)) > 0.0 ? lo : hi) = 0.5 * (lo + hi);
  for (double a : {0.3, 1.0, 40.0}) {
    Eigen::MatrixXd X(2, 1);
    X << a, 0.0;
    PairwiseRankerOptions options;
    options.l2 = l2;
    absl::StatusOr<PairwiseRanker> fit = FitPairwiseRanker(X, Eigen::Vector2i(1, 0), Eigen::Vector2i(4, 4), options);
    ASSERT_TRUE(fit.ok()) << fit.status();
    EXPECT_NEAR(fit->scale[0], a / std::sqrt(2.0), 1e-12 * a);
    EXPECT_NEAR(fit->weights[0], lo, 1e-9) << "a = " << a;
    EXPECT_EQ(fit->pairs, 1);
    EXPECT_GT(fit->Score(X)[0], fit->Score(X)[1]);
  }
}

// 30 objects of 20 grasps; a grasp holds when x0 - 0.5 x1 + noise exceeds its object's threshold.
// Column 2 is the object's identity (constant on the object) and predicts the object's pooled
// success rate: a pooled classifier would use it, a ranking within the object cannot.
struct Objects {
  Eigen::MatrixXd X;
  Eigen::VectorXi y, group;
};
Objects MakeObjects(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int G = 30, per = 20;
  Objects o;
  o.X.resize(G * per, 3);
  o.y.resize(G * per);
  o.group.resize(G * per);
  for (int g = 0; g < G; ++g) {
    const double identity = normal(rng);
    for (int k = 0; k < per; ++k) {
      const int i = g * per + k;
      o.X(i, 0) = normal(rng);
      o.X(i, 1) = normal(rng);
      o.X(i, 2) = identity;
      o.y[i] = o.X(i, 0) - 0.5 * o.X(i, 1) + 0.3 * normal(rng) > -identity ? 1 : 0;
      o.group[i] = 100 + g;
    }
  }
  return o;
}

TEST(PairwiseRankerTest, LearnsTheWithinObjectDirectionAndGivesObjectIdentityNoWeight) {
  const Objects train = MakeObjects(11), test = MakeObjects(12);
  absl::StatusOr<PairwiseRanker> fit = FitPairwiseRanker(train.X, train.y, train.group);
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_GT(fit->weights[0], 0.0);
  EXPECT_NEAR(fit->weights[1] / fit->weights[0], -0.5, 0.15);
  EXPECT_EQ(fit->weights[2], 0.0);  // no pair sees a column constant on every object
  EXPECT_EQ(fit->scale[2], 1.0);    // zero within-object spread -> unit scale
  // Held-out objects: ranked within each object almost perfectly.
  const std::vector<int> strata(test.group.data(), test.group.data() + test.group.size());
  absl::StatusOr<double> within = StratifiedMannWhitneyAuc(fit->Score(test.X), test.y, strata);
  ASSERT_TRUE(within.ok()) << within.status();
  EXPECT_GT(*within, 0.93);
  // At the minimizer the gradient vanishes: a fit that stopped early would not pass.
  EXPECT_GE(fit->iterations, 2);
  EXPECT_LT(fit->iterations, 100);
}

TEST(PairwiseRankerTest, ShiftingOneObjectChangesNeitherTheWeightsNorItsOrder) {
  const Objects train = MakeObjects(21);
  Eigen::MatrixXd shifted = train.X;
  for (Eigen::Index i = 0; i < shifted.rows(); ++i) {
    if (train.group[i] == 105) shifted.row(i) += Eigen::RowVector3d(7.0, -3.0, 2.0);
  }
  absl::StatusOr<PairwiseRanker> a = FitPairwiseRanker(train.X, train.y, train.group);
  absl::StatusOr<PairwiseRanker> b = FitPairwiseRanker(shifted, train.y, train.group);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(a->scale.isApprox(b->scale, 1e-12));
  EXPECT_LT((a->weights - b->weights).lpNorm<Eigen::Infinity>(), 1e-9);
  const Eigen::VectorXd sa = a->Score(train.X).segment(100, 20), sb = b->Score(shifted).segment(100, 20);
  const Eigen::VectorXd diff = sb - sa;  // a constant: same order within the shifted object
  EXPECT_LT(diff.maxCoeff() - diff.minCoeff(), 1e-9);
}

TEST(PairwiseRankerTest, SeparablePairsStayFiniteThroughTheL2Penalty) {
  Eigen::MatrixXd X(4, 1);
  X << 2.0, 1.0, 5.0, 4.0;  // the positive is larger in both groups
  absl::StatusOr<PairwiseRanker> fit = FitPairwiseRanker(X, Eigen::Vector4i(1, 0, 1, 0), Eigen::Vector4i(0, 0, 1, 1));
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_TRUE(std::isfinite(fit->weights[0]));
  EXPECT_GT(fit->weights[0], 1.0);
  EXPECT_EQ(fit->groups_used, 2);
}

TEST(PairwiseRankerTest, RejectsBadInputNamingIt) {
  Eigen::MatrixXd X(3, 2);
  X << 1, 2, 3, 4, 5, 6;
  const Eigen::Vector3i y(1, 0, 1), g(0, 0, 1);
  EXPECT_TRUE(FitPairwiseRanker(X, y, g).ok());
  EXPECT_FALSE(FitPairwiseRanker(X, Eigen::Vector2i(1, 0), g).ok());
  X(2, 1) = std::nan("");
  absl::StatusOr<PairwiseRanker> nan = FitPairwiseRanker(X, y, g);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("row 2 column 1 is nan"), std::string::npos) << nan.status();
  X(2, 1) = 6;
  EXPECT_NE(FitPairwiseRanker(X, Eigen::Vector3i(1, 2, 0), g).status().message().find("label 1 is 2"),
            std::string::npos);
  // Each group has one class only: no pair.
  EXPECT_NE(FitPairwiseRanker(X, y, Eigen::Vector3i(0, 1, 2)).status().message().find("no group"), std::string::npos);
  PairwiseRankerOptions bad;
  bad.l2 = 0.0;
  EXPECT_NE(FitPairwiseRanker(X, y, g, bad).status().message().find("l2 must be > 0, is 0"), std::string::npos);
  bad.l2 = 1e-3;
  bad.max_pairs = 0;
  EXPECT_NE(FitPairwiseRanker(X, y, g, bad).status().message().find("1 within-group pairs, more than max_pairs 0"),
            std::string::npos);
}

}  // namespace
}  // namespace graspd::models
