#include "models/metric/kde_ranker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace graspd::models {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::MatrixXd Gaussian(int n, int D, std::uint64_t seed, double sd = 1.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, sd);
  Eigen::MatrixXd X(n, D);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < D; ++d) X(i, d) = normal(rng);
  return X;
}

// Eq. 1 evaluated directly: k nearest positives in D_M by brute force, then
// p = (1/k) sum_j prod_{d active} N(sqrt(m_d) q_d; sqrt(m_d) x_jd, h_d^2).
double NaiveEq1(const Eigen::MatrixXd& P, const Eigen::VectorXd& m, const Eigen::VectorXd& h,
                const Eigen::RowVectorXd& q, int k) {
  std::vector<std::pair<double, int>> dist;
  for (int j = 0; j < P.rows(); ++j) {
    double d2 = 0.0;
    for (int d = 0; d < P.cols(); ++d) d2 += m[d] * (q[d] - P(j, d)) * (q[d] - P(j, d));
    dist.push_back({d2, j});
  }
  std::sort(dist.begin(), dist.end());
  double p = 0.0;
  for (int t = 0; t < k; ++t) {
    const int j = dist[t].second;
    double prod = 1.0;
    for (int d = 0; d < P.cols(); ++d) {
      if (m[d] <= 0.0) continue;
      const double diff = std::sqrt(m[d]) * (q[d] - P(j, d));
      prod *= std::exp(-0.5 * diff * diff / (h[d] * h[d])) / (std::sqrt(2.0 * kPi) * h[d]);
    }
    p += prod;
  }
  return p / k;
}

TEST(KdeRankerTest, EqualsDirectEvaluationOfEquationOne) {
  const Eigen::MatrixXd P = Gaussian(60, 6, 1);
  Eigen::VectorXd m(6);
  m << 0.5, 2.0, 0.0, 1.0, 0.1, 0.0;  // two dimensions switched off by LMNN
  KdeOptions options;
  options.k = 5;
  auto kde = KdeRanker::Fit(P, m, options);
  ASSERT_TRUE(kde.ok()) << kde.status();
  const Eigen::MatrixXd Q = Gaussian(25, 6, 2, 1.3);
  const Eigen::VectorXd ll = kde->LogLikelihood(Q);
  for (int q = 0; q < Q.rows(); ++q) {
    const double naive = NaiveEq1(P, m, kde->bandwidths(), Q.row(q), 5);
    EXPECT_NEAR(ll[q], std::log(naive), 1e-10) << "query " << q;
  }
  EXPECT_EQ(kde->bandwidths()[2], 0.0);  // inactive dimensions have no bandwidth
}

TEST(KdeRankerTest, SilvermanBandwidthFromEmbeddedSpread) {
  const Eigen::MatrixXd P = Gaussian(80, 3, 3);
  Eigen::VectorXd m(3);
  m << 4.0, 1.0, 0.25;
  auto kde = KdeRanker::Fit(P, m);
  ASSERT_TRUE(kde.ok());
  const double n = 80.0, A = 3.0;
  const double factor = std::pow(4.0 / ((A + 2.0) * n), 1.0 / (A + 4.0));
  for (int d = 0; d < 3; ++d) {
    const Eigen::VectorXd z = std::sqrt(m[d]) * P.col(d);
    const double sd = std::sqrt((z.array() - z.mean()).square().sum() / (n - 1.0));
    EXPECT_NEAR(kde->bandwidths()[d], factor * sd, 1e-12);
  }
  KdeOptions scott;
  scott.rule = BandwidthRule::kScott;
  auto kde_s = KdeRanker::Fit(P, m, scott);
  ASSERT_TRUE(kde_s.ok());
  EXPECT_NEAR(kde_s->bandwidths()[0] / kde->bandwidths()[0], std::pow(n, -1.0 / 7.0) / factor, 1e-12);
}

TEST(KdeRankerTest, StableForFarQueriesAndConstantDimensions) {
  Eigen::MatrixXd P = Gaussian(30, 4, 4);
  P.col(3).setConstant(0.7);  // constant over the demonstrations -> floored bandwidth
  auto kde = KdeRanker::Fit(P, Eigen::VectorXd::Ones(4));
  ASSERT_TRUE(kde.ok());
  EXPECT_GT(kde->bandwidths()[3], 0.0);
  Eigen::MatrixXd Q(2, 4);
  Q << 0.0, 0.0, 0.0, 0.7,
       60.0, -60.0, 60.0, 0.7;  // exp(-huge) underflows in a direct evaluation
  const Eigen::VectorXd ll = kde->LogLikelihood(Q);
  EXPECT_TRUE(std::isfinite(ll[1]));
  EXPECT_LT(ll[1], ll[0] - 100.0);
}

// Sparse histogram features: most dimensions constant over the positives. The floor follows the
// median of the dimensions that do vary, so a query off the demonstrations' support in a
// constant dimension gets a finite, moderate penalty (not -1e12 from a 1e-6 bandwidth).
TEST(KdeRankerTest, FloorIgnoresDimensionsConstantOverThePositives) {
  constexpr int kVarying = 3, kConstant = 9;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(40, kVarying + kConstant);
  P.leftCols(kVarying) = Gaussian(40, kVarying, 8);
  const Eigen::VectorXd m = Eigen::VectorXd::Ones(kVarying + kConstant);
  KdeOptions options;
  auto kde = KdeRanker::Fit(P, m, options);
  ASSERT_TRUE(kde.ok()) << kde.status();
  const double varying_min = kde->bandwidths().head(kVarying).minCoeff();
  for (int d = kVarying; d < kVarying + kConstant; ++d) {
    EXPECT_GE(kde->bandwidths()[d], options.relative_floor * varying_min) << d;
  }
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(2, kVarying + kConstant);
  Q(1, kVarying) = 1.0;  // one standardized unit off in a constant dimension
  const Eigen::VectorXd ll = kde->LogLikelihood(Q);
  EXPECT_LT(ll[1], ll[0]);
  EXPECT_GT(ll[1], ll[0] - 1000.0);
}

// The input floor: h_d >= f sqrt(m_d), the kernel's sd in input units at least f. A dimension
// constant over the positives (a colour no demonstration had) leaves the global floor; a
// dimension whose rule bandwidth is larger keeps it. Closed form per dimension, and the penalty
// of a query off the positives in one constant dimension, -(sqrt(m) dx / h)^2 / 2, is bounded by
// (dx / f)^2 / 2 whatever the LMNN weight.
TEST(KdeRankerTest, InputFloorBoundsEachKernelInInputUnits) {
  constexpr int kVarying = 3, kConstant = 4, D = kVarying + kConstant;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(40, D);
  P.leftCols(kVarying) = Gaussian(40, kVarying, 8);
  P.col(0) *= 0.05;  // a tight varying dimension: its rule bandwidth is below the input floor
  Eigen::VectorXd m(D);
  m << 1.0, 4.0, 0.5, 2.0, 9.0, 0.0, 3.0;  // one constant dimension switched off
  auto without = KdeRanker::Fit(P, m);
  ASSERT_TRUE(without.ok()) << without.status();
  KdeOptions options;
  options.input_floor = 0.25;
  auto kde = KdeRanker::Fit(P, m, options);
  ASSERT_TRUE(kde.ok()) << kde.status();
  for (int d = 0; d < D; ++d) {
    const double expected = m[d] == 0.0 ? 0.0 : std::max(without->bandwidths()[d], 0.25 * std::sqrt(m[d]));
    EXPECT_NEAR(kde->bandwidths()[d], expected, 1e-12) << "dimension " << d;
  }
  EXPECT_GT(kde->bandwidths()[0], without->bandwidths()[0]);   // raised to 0.25
  EXPECT_EQ(kde->bandwidths()[1], without->bandwidths()[1]);   // the rule gives ~1.3 > 0.25 sqrt(4)
  for (int d = kVarying; d < D; ++d) {
    if (m[d] > 0.0) EXPECT_GT(kde->bandwidths()[d], 2.0 * without->bandwidths()[d]) << d;
  }
  // One input unit off in the constant dimension of weight 9: the same neighbours, so the
  // log-likelihood drops by exactly (sqrt(9) * 1 / h)^2 / 2 = (1 / 0.25)^2 / 2 = 8.
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(2, D);
  Q(1, 4) = 1.0;
  const Eigen::VectorXd ll = kde->LogLikelihood(Q), ll_without = without->LogLikelihood(Q);
  EXPECT_NEAR(ll[0] - ll[1], 8.0, 1e-9);
  EXPECT_GT(ll_without[0] - ll_without[1], 4.0 * (ll[0] - ll[1]));
}

TEST(KdeRankerTest, RejectsABadInputFloor) {
  for (const double bad : {-0.1, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    KdeOptions options;
    options.input_floor = bad;
    const auto kde = KdeRanker::Fit(Gaussian(10, 3, 1), Eigen::VectorXd::Ones(3), options);
    ASSERT_FALSE(kde.ok()) << bad;
    EXPECT_NE(kde.status().message().find("input_floor must be finite and >= 0"), std::string::npos) << kde.status();
  }
}

TEST(KdeRankerTest, CrossValidationShrinksOversmoothedBandwidthAndRoundTrips) {
  // Tight clusters far apart: the global-spread rule oversmooths; leave-one-out picks c < 1.
  Eigen::MatrixXd P = Gaussian(90, 2, 5, 0.05);
  for (int i = 0; i < 90; ++i) P(i, 0) += 3.0 * (i % 3);
  KdeOptions options;
  options.cross_validate = true;
  auto kde = KdeRanker::Fit(P, Eigen::VectorXd::Ones(2), options);
  ASSERT_TRUE(kde.ok());
  EXPECT_LT(kde->cv_factor(), 0.5);
  EXPECT_GE(kde->cv_factor(), options.cv_min_factor);
  auto copy = KdeRanker::FromParameters(P, Eigen::VectorXd::Ones(2), kde->bandwidths(), kde->k());
  ASSERT_TRUE(copy.ok());
  const Eigen::MatrixXd Q = Gaussian(10, 2, 6);
  EXPECT_EQ(copy->LogLikelihood(Q), kde->LogLikelihood(Q));
}

TEST(KdeRankerTest, RejectsBadInput) {
  EXPECT_FALSE(KdeRanker::Fit(Gaussian(1, 3, 1), Eigen::VectorXd::Ones(3)).ok());
  EXPECT_FALSE(KdeRanker::Fit(Gaussian(10, 3, 1), Eigen::VectorXd::Zero(3)).ok());
  EXPECT_FALSE(KdeRanker::Fit(Gaussian(10, 3, 1), Eigen::VectorXd::Ones(2)).ok());
  KdeOptions bad;
  bad.k = 0;
  EXPECT_FALSE(KdeRanker::Fit(Gaussian(10, 3, 1), Eigen::VectorXd::Ones(3), bad).ok());
}

}  // namespace
}  // namespace graspd::models
