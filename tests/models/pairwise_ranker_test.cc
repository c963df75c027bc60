#include "models/stats/pairwise_ranker.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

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

struct Objects {
  Eigen::MatrixXd X;
  Eigen::VectorXi y, group;
};
// G objects of `per` rows with `cols` columns and group ids first_group + g. Per object one
// normal draw `shared`, then per row `row(rng, normal, shared, x)` fills the row x and returns
// its label.
template <typename Row>
Objects MakeGroups(std::uint64_t seed, int G, int per, int cols, int first_group, Row row) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Objects o;
  o.X.resize(G * per, cols);
  o.y.resize(G * per);
  o.group.resize(G * per);
  for (int g = 0; g < G; ++g) {
    const double shared = normal(rng);
    for (int k = 0; k < per; ++k) {
      const int i = g * per + k;
      auto x = o.X.row(i);
      o.y[i] = row(rng, normal, shared, x);
      o.group[i] = first_group + g;
    }
  }
  return o;
}

// 30 objects of 20 grasps; a grasp holds when x0 - 0.5 x1 + noise exceeds its object's threshold.
// Column 2 is the object's identity (constant on the object) and predicts the object's pooled
// success rate: a pooled classifier would use it, a ranking within the object cannot.
Objects MakeObjects(std::uint64_t seed) {
  return MakeGroups(seed, 30, 20, 3, 100, [](auto& rng, auto& normal, double identity, auto& x) {
    x(0) = normal(rng);
    x(1) = normal(rng);
    x(2) = identity;
    return x(0) - 0.5 * x(1) + 0.3 * normal(rng) > -identity ? 1 : 0;
  });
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

namespace graspd::models {
namespace {

TEST(PairwiseRankerQuadraticTest, ExpansionIsTheColumnsSquaresAndProductsInOrder) {
  Eigen::MatrixXd Z(2, 3);
  Z << 1, 2, 3,
      -1, 0.5, 4;
  EXPECT_EQ(QuadraticColumns(3), 9);
  EXPECT_EQ(QuadraticColumns(14), 119);
  const Eigen::MatrixXd E = ExpandQuadratic(Z);
  ASSERT_EQ(E.cols(), 9);
  Eigen::MatrixXd expected(2, 9);
  expected << 1, 2, 3, 1, 4, 9, 2, 3, 6,
      -1, 0.5, 4, 1, 0.25, 16, -0.5, -4, 2;
  EXPECT_EQ(E, expected);
}

// 40 objects of 24 grasps; a grasp holds when |x0 - c_g| < 0.8 (c_g the object's centre, which
// also shifts x1's mean): success peaks inside the range of x0, so no linear score orders it.
Objects MakePeaked(std::uint64_t seed) {
  return MakeGroups(seed, 40, 24, 2, 0, [](auto& rng, auto& normal, double shared, auto& x) {
    const double centre = 0.3 * shared;
    x(0) = centre + 1.2 * normal(rng);
    x(1) = centre + normal(rng);
    return std::abs(x(0) - centre) < 0.8 ? 1 : 0;
  });
}

TEST(PairwiseRankerQuadraticTest, RanksAPeakedDependenceThatTheLinearFormCannot) {
  const Objects train = MakePeaked(21), test = MakePeaked(22);
  PairwiseRankerOptions quadratic;
  quadratic.form = RankerForm::kQuadratic;
  absl::StatusOr<PairwiseRanker> q = FitPairwiseRanker(train.X, train.y, train.group, quadratic);
  absl::StatusOr<PairwiseRanker> l = FitPairwiseRanker(train.X, train.y, train.group);
  ASSERT_TRUE(q.ok()) << q.status();
  ASSERT_TRUE(l.ok()) << l.status();
  EXPECT_EQ(q->form, RankerForm::kQuadratic);
  ASSERT_EQ(q->weights.size(), QuadraticColumns(2));
  // e = [z0, z1, z0^2, z1^2, z0 z1]: the peak is the negative weight on z0^2.
  EXPECT_LT(q->weights[2], 0.0);
  EXPECT_GT(std::abs(q->weights[2]), 5.0 * std::abs(q->weights[3]));
  const std::vector<int> strata(test.group.data(), test.group.data() + test.group.size());
  absl::StatusOr<double> auc_q = StratifiedMannWhitneyAuc(q->Score(test.X), test.y, strata);
  absl::StatusOr<double> auc_l = StratifiedMannWhitneyAuc(l->Score(test.X), test.y, strata);
  ASSERT_TRUE(auc_q.ok() && auc_l.ok());
  EXPECT_GT(*auc_q, 0.9);
  EXPECT_LT(*auc_l, 0.65);
}

// The quadratic form is the linear form fitted on e(clip(z)), its standardization folded into
// the weights: score differences within a group are the same.
TEST(PairwiseRankerQuadraticTest, IsTheLinearFormOnTheClippedExpansion) {
  const Objects train = MakePeaked(31);
  PairwiseRankerOptions quadratic;
  quadratic.form = RankerForm::kQuadratic;
  quadratic.clip = 1.5;  // clips a visible share of the rows
  absl::StatusOr<PairwiseRanker> q = FitPairwiseRanker(train.X, train.y, train.group, quadratic);
  absl::StatusOr<PairwiseRanker> l = FitPairwiseRanker(train.X, train.y, train.group);
  ASSERT_TRUE(q.ok()) << q.status();
  ASSERT_TRUE(l.ok()) << l.status();
  EXPECT_EQ(q->mean, l->mean);
  EXPECT_EQ(q->scale, l->scale);
  Eigen::MatrixXd Z = (train.X.rowwise() - l->mean.transpose()).array().rowwise() / l->scale.transpose().array();
  EXPECT_GT((Z.array().abs() > 1.5).count(), 20);
  Z = Z.cwiseMax(-1.5).cwiseMin(1.5);
  const Eigen::MatrixXd E = ExpandQuadratic(Z);
  absl::StatusOr<PairwiseRanker> on_e = FitPairwiseRanker(E, train.y, train.group);
  ASSERT_TRUE(on_e.ok()) << on_e.status();
  EXPECT_EQ(q->pairs, on_e->pairs);
  EXPECT_NEAR(q->loss, on_e->loss, 1e-12);
  const Eigen::VectorXd a = q->Score(train.X), b = on_e->Score(E);
  for (Eigen::Index i = 1; i < a.size(); ++i) EXPECT_NEAR(a[i] - a[0], b[i] - b[0], 1e-9) << i;
}

TEST(PairwiseRankerQuadraticTest, RejectsANonPositiveClip) {
  const Objects train = MakePeaked(41);
  PairwiseRankerOptions quadratic;
  quadratic.form = RankerForm::kQuadratic;
  quadratic.clip = 0.0;
  absl::StatusOr<PairwiseRanker> q = FitPairwiseRanker(train.X, train.y, train.group, quadratic);
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(q.status().message().find("clip must be > 0, is 0"), std::string::npos) << q.status();
}

}  // namespace
}  // namespace graspd::models
