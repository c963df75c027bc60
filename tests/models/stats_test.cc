#include <cmath>

#include <gtest/gtest.h>

#include "models/stats/incomplete_beta.h"
#include "models/stats/pca.h"
#include "models/stats/welch_t_test.h"

namespace graspd::models {
namespace {

constexpr double kPi = 3.14159265358979323846;

// I_x(a, b) for integers = P(Binomial(a + b - 1, x) >= a) = sum_{j=a}^{a+b-1} C(n, j) x^j (1-x)^(n-j).
double BinomialTail(int a, int b, double x) {
  const int n = a + b - 1;
  double s = 0.0;
  for (int j = a; j <= n; ++j) {
    const double log_c = std::lgamma(n + 1.0) - std::lgamma(j + 1.0) - std::lgamma(n - j + 1.0);
    s += std::exp(log_c + j * std::log(x) + (n - j) * std::log1p(-x));
  }
  return s;
}

TEST(IncompleteBetaTest, ClosedForms) {
  for (double x : {0.0, 1e-6, 0.1, 0.37, 0.5, 0.81, 0.999, 1.0}) {
    EXPECT_NEAR(RegularizedIncompleteBeta(3.5, 1.0, x), std::pow(x, 3.5), 1e-13);          // I_x(a,1) = x^a
    EXPECT_NEAR(RegularizedIncompleteBeta(1.0, 2.5, x), 1.0 - std::pow(1.0 - x, 2.5), 1e-13);
    EXPECT_NEAR(RegularizedIncompleteBeta(2.0, 2.0, x), 3 * x * x - 2 * x * x * x, 1e-13);
  }
  EXPECT_NEAR(RegularizedIncompleteBeta(7.3, 7.3, 0.5), 0.5, 1e-13);
  for (auto [a, b] : {std::pair{3, 7}, std::pair{10, 4}, std::pair{25, 30}, std::pair{200, 300}}) {
    for (double x : {0.05, 0.2, 0.4, 0.45, 0.6, 0.9}) {
      EXPECT_NEAR(RegularizedIncompleteBeta(a, b, x), BinomialTail(a, b, x), 1e-11) << a << "," << b << "," << x;
    }
  }
  EXPECT_TRUE(std::isnan(RegularizedIncompleteBeta(-1.0, 2.0, 0.5)));
  EXPECT_TRUE(std::isnan(RegularizedIncompleteBeta(1.0, 2.0, 1.5)));
}

TEST(StudentTTest, ClosedFormCdfsForSmallDegreesOfFreedom) {
  for (double t : {-30.0, -4.0, -1.3, -0.2, 0.0, 0.5, 1.0, 2.2, 7.0, 100.0}) {
    // nu = 1 (Cauchy): F = 1/2 + atan(t) / pi
    EXPECT_NEAR(StudentTCdf(t, 1.0), 0.5 + std::atan(t) / kPi, 1e-13) << t;
    // nu = 2: F = 1/2 + t / (2 sqrt(2 + t^2))
    EXPECT_NEAR(StudentTCdf(t, 2.0), 0.5 + t / (2.0 * std::sqrt(2.0 + t * t)), 1e-13) << t;
    // nu = 3: F = 1/2 + (1/pi) [ (t/sqrt3) / (1 + t^2/3) + atan(t/sqrt3) ]
    const double u = t / std::sqrt(3.0);
    EXPECT_NEAR(StudentTCdf(t, 3.0), 0.5 + (u / (1.0 + u * u) + std::atan(u)) / kPi, 1e-13) << t;
    // nu = 4: F = 1/2 + (3/8) (t / sqrt(1 + t^2/4)) (1 - t^2 / (12 (1 + t^2/4)))
    const double q = 1.0 + t * t / 4.0;
    EXPECT_NEAR(StudentTCdf(t, 4.0), 0.5 + 0.375 * (t / std::sqrt(q)) * (1.0 - t * t / (12.0 * q)), 1e-13) << t;
  }
}

TEST(StudentTTest, TableQuantiles) {
  // Two-sided critical values from standard t tables: P(|T| >= t) = alpha.
  EXPECT_NEAR(StudentTTwoSidedPValue(2.228138852, 10.0), 0.05, 1e-6);
  EXPECT_NEAR(StudentTTwoSidedPValue(2.845339707, 20.0), 0.01, 1e-6);
  EXPECT_NEAR(StudentTTwoSidedPValue(2.015048373, 5.0), 0.10, 1e-6);
  EXPECT_NEAR(StudentTTwoSidedPValue(1.959963985, 1e7), 0.05, 1e-6);  // -> normal
  EXPECT_EQ(StudentTTwoSidedPValue(std::numeric_limits<double>::infinity(), 3.0), 0.0);
  EXPECT_DOUBLE_EQ(StudentTTwoSidedPValue(0.0, 3.0), 1.0);
}

TEST(WelchTTestTest, HandComputedStatistics) {
  // a = {1..5}: mean 3, s^2 = 2.5; b = {3,5,7,9}: mean 6, s^2 = 20/3.
  //   se^2 = 2.5/5 + (20/3)/4 = 13/6, t = -3 / sqrt(13/6)
  //   df = (13/6)^2 / ((1/2)^2/4 + (5/3)^2/3) = (169/36) / (1/16 + 25/27)
  Eigen::VectorXd a(5), b(4);
  a << 1, 2, 3, 4, 5;
  b << 3, 5, 7, 9;
  auto r = WelchTTest(a, b);
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r->mean_a, 3.0);
  EXPECT_DOUBLE_EQ(r->mean_b, 6.0);
  EXPECT_NEAR(r->variance_b, 20.0 / 3.0, 1e-14);
  EXPECT_NEAR(r->t, -3.0 / std::sqrt(13.0 / 6.0), 1e-14);
  EXPECT_NEAR(r->df, (169.0 / 36.0) / (1.0 / 16.0 + 25.0 / 27.0), 1e-12);
  EXPECT_GT(r->p_value, 0.05);
  EXPECT_LT(r->p_value, 0.2);

  // Equal sizes and variances: df = 2 (n - 1) = 4, so p has the nu = 4 closed form.
  Eigen::VectorXd c(3), d(3);
  c << 1, 2, 3;
  d << 4, 5, 6;
  auto e = WelchTTest(c, d);
  ASSERT_TRUE(e.ok());
  const double t = -3.0 / std::sqrt(2.0 / 3.0);
  EXPECT_NEAR(e->t, t, 1e-14);
  EXPECT_NEAR(e->df, 4.0, 1e-12);
  const double q = 1.0 + t * t / 4.0;
  const double F = 0.5 + 0.375 * (std::abs(t) / std::sqrt(q)) * (1.0 - t * t / (12.0 * q));
  EXPECT_NEAR(e->p_value, 2.0 * (1.0 - F), 1e-12);

  // Both constant: p = 1 for equal means, 0 otherwise.
  EXPECT_DOUBLE_EQ(WelchTTest(Eigen::VectorXd::Constant(3, 2.0), Eigen::VectorXd::Constant(4, 2.0))->p_value, 1.0);
  EXPECT_DOUBLE_EQ(WelchTTest(Eigen::VectorXd::Constant(3, 2.0), Eigen::VectorXd::Constant(4, 3.0))->p_value, 0.0);
  EXPECT_FALSE(WelchTTest(Eigen::VectorXd::Constant(1, 2.0), d).ok());
}

TEST(WelchTTestTest, PerColumnSelectionPicksSeparatingMetrics) {
  // Column 1 separates the classes strongly, column 2 weakly, columns 0 and 3 not at all.
  Eigen::MatrixXd X(8, 4);
  X << 0.1, 5.0, 1.0, 3.0,
       0.4, 5.2, 1.4, 2.0,
       0.2, 4.9, 0.9, 1.0,
       0.3, 5.1, 1.3, 4.0,
       0.2, 1.0, 0.8, 3.0,
       0.3, 1.1, 0.7, 1.0,
       0.1, 0.9, 1.1, 4.0,
       0.4, 1.2, 0.6, 2.0;
  Eigen::VectorXi y(8);
  y << 1, 1, 1, 1, 0, 0, 0, 0;
  auto tests = WelchTTestPerColumn(X, y);
  ASSERT_TRUE(tests.ok());
  ASSERT_EQ(tests->size(), 4u);
  EXPECT_DOUBLE_EQ((*tests)[3].p_value, 1.0);  // identical groups
  EXPECT_EQ(SelectSmallestP(*tests, 2), (std::vector<int>{1, 2}));
  EXPECT_EQ(SelectSmallestP(*tests, 10).size(), 4u);
}

TEST(PcaTest, HandComputedTwoDimensionalExample) {
  // Points (2,2), (-2,-2), (1,-1), (-1,1): mean 0, C = [[10/3, 2], [2, 10/3]]
  //   eigenvalues 10/3 +- 2 = 16/3, 4/3 ; vectors (1,1)/sqrt2, (1,-1)/sqrt2 ; ratio 0.8, 0.2.
  Eigen::MatrixXd X(4, 2);
  X << 2, 2, -2, -2, 1, -1, -1, 1;
  PcaOptions options;
  options.standardize = false;
  options.num_components = 1;
  auto pca = Pca::Fit(X, options);
  ASSERT_TRUE(pca.ok()) << pca.status();
  EXPECT_NEAR(pca->eigenvalues()[0], 16.0 / 3.0, 1e-12);
  EXPECT_NEAR(pca->eigenvalues()[1], 4.0 / 3.0, 1e-12);
  EXPECT_NEAR(pca->explained_variance_ratio()[0], 0.8, 1e-12);
  ASSERT_EQ(pca->num_components(), 1);
  EXPECT_NEAR(pca->components()(0, 0), 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(pca->components()(1, 0), 1.0 / std::sqrt(2.0), 1e-12);
  const Eigen::MatrixXd scores = pca->Transform(X);
  EXPECT_NEAR(scores(0, 0), 2.0 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(scores(2, 0), 0.0, 1e-12);
}

TEST(PcaTest, StandardizedPcaIgnoresColumnUnitsAndRoundTrips) {
  Eigen::MatrixXd X(6, 3);
  X << 1, 2, 0.5, 2, 1, 0.1, 3, 5, 0.7, 4, 3, 0.2, 5, 6, 0.9, 6, 4, 0.4;
  Eigen::MatrixXd Xs = X;
  Xs.col(0) *= 1000.0;  // millimetres instead of metres
  Xs.col(2) = Xs.col(2).array() + 7.0;
  PcaOptions options;
  options.num_components = 2;
  auto a = Pca::Fit(X, options);
  auto b = Pca::Fit(Xs, options);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT((a->Transform(X) - b->Transform(Xs)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(a->explained_variance_ratio().sum(), 1.0, 1e-12);
  // Scores are uncorrelated with variances equal to the eigenvalues.
  const Eigen::MatrixXd S = a->Transform(X);
  const Eigen::MatrixXd cov = (S.transpose() * S) / (X.rows() - 1.0);
  EXPECT_NEAR(cov(0, 1), 0.0, 1e-10);
  EXPECT_NEAR(cov(0, 0), a->eigenvalues()[0], 1e-10);
  auto copy = Pca::FromParameters(a->mean(), a->scale(), a->components());
  ASSERT_TRUE(copy.ok());
  EXPECT_EQ(copy->Transform(X), a->Transform(X));
  EXPECT_FALSE(Pca::FromParameters(a->mean(), a->scale(), 2.0 * a->components()).ok());
}

}  // namespace
}  // namespace graspd::models
