#include "models/gp/gp_classifier.h"

#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "models/gp/ard_se_kernel.h"
#include "models/gp/gp_moments_internal.h"
#include "models/gp/laplace_marginal_gradient.h"
#include "models/gp/laplace_posterior.h"
#include "models/gp/logistic_gaussian_integral.h"
#include "tests/models/gp_test_util.h"

namespace graspd::models {
namespace {

using testing::BruteLogisticGaussian;
using testing::RefSigmoid;

ArdSeKernel MakeKernel(const Eigen::VectorXd& l, double sf) {
  auto k = ArdSeKernel::Create(l, sf);
  EXPECT_TRUE(k.ok()) << k.status();
  return *k;
}

// Random inputs with labels from a noisy nonlinear rule, y in {-1, +1}.
void RandomProblem(int n, int D, std::uint64_t seed, Eigen::MatrixXd* X, Eigen::VectorXd* y) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  X->resize(n, D);
  y->resize(n);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < D; ++d) (*X)(i, d) = normal(rng);
    const double score = (*X)(i, 0) - 0.5 * (*X)(i, D > 1 ? 1 : 0) * (*X)(i, 0) + 0.7 * normal(rng);
    (*y)[i] = score > 0.0 ? 1.0 : -1.0;
  }
}

TEST(ArdSeKernelTest, ClosedFormValuesAndDerivatives) {
  Eigen::MatrixXd X(2, 2);
  X << 0.0, 0.0,
       1.0, 2.0;
  Eigen::VectorXd l(2);
  l << 1.0, 2.0;
  const ArdSeKernel k = MakeKernel(l, 1.5);
  const Eigen::MatrixXd K = k.Gram(X);
  // k(x1, x2) = 1.5^2 exp(-1/2 ((1/1)^2 + (2/2)^2)) = 2.25 e^-1
  EXPECT_DOUBLE_EQ(K(0, 0), 2.25);
  EXPECT_NEAR(K(0, 1), 2.25 * std::exp(-1.0), 1e-15);
  EXPECT_EQ(K(0, 1), K(1, 0));
  EXPECT_NEAR(k.Cross(X.topRows(1), X.bottomRows(1))(0, 0), 2.25 * std::exp(-1.0), 1e-15);
  // dK/dlog l_0 = K .* (dx_0 / l_0)^2 = K(0,1) * 1 ; dK/dlog l_1 = K(0,1) * (2/2)^2 ; dK/dlog sf = 2K
  EXPECT_NEAR(k.GramDerivative(X, K, 0)(0, 1), K(0, 1), 1e-15);
  EXPECT_NEAR(k.GramDerivative(X, K, 1)(0, 1), K(0, 1), 1e-15);
  EXPECT_NEAR(k.GramDerivative(X, K, 2)(0, 1), 2.0 * K(0, 1), 1e-15);
  EXPECT_EQ(k.GramDerivative(X, K, 0)(0, 0), 0.0);
  EXPECT_FALSE(ArdSeKernel::Create(l, -1.0).ok());
  l[1] = 0.0;
  EXPECT_FALSE(ArdSeKernel::Create(l, 1.0).ok());
}

// One training point, y = +1, K = [s]: the mode solves f = s (1 - sigma(f)) (f = K grad log p),
// solved here by a hand-written scalar Newton iteration; then
//   log q = -f^2 / (2 s) + log sigma(f) - 1/2 log(1 + s W),  W = sigma(f)(1 - sigma(f)).
TEST(LaplacePosteriorTest, OnePointModeAndMarginalMatchScalarNewton) {
  const double s = 2.7;
  double f = 0.0;
  for (int it = 0; it < 100; ++it) {
    const double p = RefSigmoid(f);
    const double g = f - s * (1.0 - p);  // root of g
    const double dg = 1.0 + s * p * (1.0 - p);
    f -= g / dg;
  }
  Eigen::MatrixXd K(1, 1);
  K << s;
  Eigen::VectorXd y(1);
  y << 1.0;
  auto post = FindLaplaceMode(K, y);
  ASSERT_TRUE(post.ok()) << post.status();
  EXPECT_TRUE(post->converged);
  EXPECT_NEAR(post->f[0], f, 1e-12);
  const double p = RefSigmoid(f);
  const double expected = -f * f / (2.0 * s) + std::log(p) - 0.5 * std::log(1.0 + s * p * (1.0 - p));
  EXPECT_NEAR(post->log_marginal, expected, 1e-12);
}

// Two points with opposite labels: by symmetry f = (f, -f) with f = (s - c)(1 - sigma(f)).
TEST(LaplacePosteriorTest, TwoPointSymmetricModeMatchesScalarEquation) {
  Eigen::MatrixXd X(2, 1);
  X << -0.4, 0.4;
  const ArdSeKernel kernel = MakeKernel(Eigen::VectorXd::Constant(1, 0.7), 1.3);
  const Eigen::MatrixXd K = kernel.Gram(X);
  const double s = K(0, 0), c = K(0, 1);
  double f = 0.0;
  for (int it = 0; it < 100; ++it) {
    const double p = RefSigmoid(f);
    f -= (f - (s - c) * (1.0 - p)) / (1.0 + (s - c) * p * (1.0 - p));
  }
  Eigen::VectorXd y(2);
  y << -1.0, 1.0;
  auto post = FindLaplaceMode(K, y);
  ASSERT_TRUE(post.ok());
  EXPECT_NEAR(post->f[1], f, 1e-12);
  EXPECT_NEAR(post->f[0], -f, 1e-12);
}

TEST(LaplacePosteriorTest, ModeSatisfiesFixedPointCondition) {
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  RandomProblem(120, 3, 5, &X, &y);
  Eigen::VectorXd l(3);
  l << 0.8, 1.5, 3.0;
  const ArdSeKernel kernel = MakeKernel(l, 3.0);
  const Eigen::MatrixXd K = kernel.Gram(X);
  auto post = FindLaplaceMode(K, y);
  ASSERT_TRUE(post.ok());
  EXPECT_TRUE(post->converged);
  // f = K grad log p(y | f), grad = t - sigma(f)
  Eigen::VectorXd grad(X.rows());
  for (int i = 0; i < X.rows(); ++i) grad[i] = (y[i] + 1.0) / 2.0 - RefSigmoid(post->f[i]);
  EXPECT_LT((post->f - K * grad).cwiseAbs().maxCoeff(), 1e-8);
  // The stored B factor is the Cholesky factor of I + W^1/2 K W^1/2 at the mode.
  Eigen::VectorXd sw(X.rows());
  for (int i = 0; i < X.rows(); ++i) {
    const double p = RefSigmoid(post->f[i]);
    sw[i] = std::sqrt(p * (1.0 - p));
  }
  Eigen::MatrixXd B = sw.asDiagonal() * K * sw.asDiagonal();
  B.diagonal().array() += 1.0;
  EXPECT_LT((post->L * post->L.transpose() - B).cwiseAbs().maxCoeff(), 1e-10);
  // Warm start from a converged a gives the same mode.
  auto warm = FindLaplaceMode(K, y, {}, &post->a);
  ASSERT_TRUE(warm.ok());
  EXPECT_LT((warm->f - post->f).cwiseAbs().maxCoeff(), 1e-9);
}

// Alg. 5.1 analytic gradient vs central finite differences of log q (relative 1e-5).
TEST(LaplaceMarginalGradientTest, MatchesFiniteDifferences) {
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  RandomProblem(60, 3, 9, &X, &y);
  Eigen::VectorXd theta(4);
  theta << std::log(0.9), std::log(1.7), std::log(0.6), std::log(2.2);
  auto log_q = [&](const Eigen::VectorXd& th) {
    auto k = ArdSeKernel::FromLogParameters(th);
    auto post = FindLaplaceMode(k->Gram(X), y);
    return post->log_marginal;
  };
  auto kernel = ArdSeKernel::FromLogParameters(theta);
  ASSERT_TRUE(kernel.ok());
  const Eigen::MatrixXd K = kernel->Gram(X);
  auto post = FindLaplaceMode(K, y);
  ASSERT_TRUE(post.ok());
  const Eigen::VectorXd g = LaplaceLogMarginalGradient(*kernel, X, K, *post);
  const double h = 1e-5;
  for (int p = 0; p < theta.size(); ++p) {
    Eigen::VectorXd tp = theta, tm = theta;
    tp[p] += h;
    tm[p] -= h;
    const double fd = (log_q(tp) - log_q(tm)) / (2.0 * h);
    EXPECT_NEAR(g[p], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "parameter " << p;
  }
}

TEST(LogisticGaussianIntegralTest, MatchesHighOrderQuadratureEverywhere) {
  for (double mu : {-25.0, -6.0, -2.0, -0.5, 0.0, 0.3, 1.0, 3.0, 8.0}) {
    for (double V : {0.0, 1e-6, 0.05, 0.5, 1.0, 3.9, 4.0, 4.1, 9.0, 50.0, 400.0, 1e4}) {
      EXPECT_NEAR(LogisticGaussianIntegral(mu, V), BruteLogisticGaussian(mu, V), 1e-8)
          << "mu " << mu << " V " << V;
    }
  }
  // Not sigma(mu): latent uncertainty moves P toward 1/2.
  EXPECT_LT(LogisticGaussianIntegral(2.0, 10.0), RefSigmoid(2.0) - 0.1);
  EXPECT_DOUBLE_EQ(LogisticGaussianIntegral(0.0, 7.0), 0.5);
}

TEST(GpClassifierTest, PredictionMatchesDirectFormulas) {
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  RandomProblem(50, 2, 21, &X, &y);
  GpClassifierOptions options;
  options.optimize_hyperparameters = false;
  Eigen::VectorXd l(2);
  l << 1.1, 0.9;
  const ArdSeKernel kernel = MakeKernel(l, 2.0);
  auto gp = GpClassifier::Fit(X, y, options, &kernel);
  ASSERT_TRUE(gp.ok()) << gp.status();
  Eigen::MatrixXd Xs;
  Eigen::VectorXd unused;
  RandomProblem(7, 2, 22, &Xs, &unused);
  for (const auto backend : {GpClassifier::Backend::kAuto, GpClassifier::Backend::kPortable}) {
  SCOPED_TRACE(backend == GpClassifier::Backend::kAuto ? "auto" : "portable");
  const GpPrediction pred = gp->Predict(Xs, backend);

  // GPML Eq. 3.21 / 3.24: mean k*^T grad log p, variance k** - k*^T (K + W^-1)^-1 k*.
  const Eigen::MatrixXd K = kernel.Gram(X);
  const LaplacePosterior& post = gp->posterior();
  Eigen::VectorXd w_inv(X.rows());
  for (int i = 0; i < X.rows(); ++i) {
    const double p = RefSigmoid(post.f[i]);
    w_inv[i] = 1.0 / (p * (1.0 - p));
  }
  Eigen::MatrixXd KW = K;
  KW.diagonal() += w_inv;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(KW);
  for (int s = 0; s < Xs.rows(); ++s) {
    const Eigen::VectorXd ks = kernel.Cross(X, Xs.row(s));
    Eigen::VectorXd grad(X.rows());
    for (int i = 0; i < X.rows(); ++i) grad[i] = (y[i] + 1.0) / 2.0 - RefSigmoid(post.f[i]);
    const double mean = ks.dot(grad);
    const double var = kernel.signal_variance() - ks.dot(ldlt.solve(ks));
    EXPECT_NEAR(pred.latent_mean[s], mean, 1e-10);
    EXPECT_NEAR(pred.latent_variance[s], var, 1e-9);
    // P(success) against an independent high-order integral of sigma(f) N(f; mean, var).
    EXPECT_NEAR(pred.probability[s], BruteLogisticGaussian(mean, var), 1e-4);
  }
  // Batched == one at a time.
  for (int s = 0; s < Xs.rows(); ++s) {
    const GpPrediction one = gp->Predict(Xs.row(s), backend);
    EXPECT_NEAR(one.probability[0], pred.probability[s], 1e-12);
    EXPECT_NEAR(one.latent_variance[0], pred.latent_variance[s], 1e-12);
  }
  }
}

// The vectorized exp of the AVX-512 moments kernel against std::exp over the kernel's whole
// argument range (x = -d2 / 2 <= 0), including exact powers of two and the underflow cut.
TEST(PackedGpMomentsTest, VectorExpMatchesStdExp) {
  if (!PackedGpMoments::CpuSupported()) GTEST_SKIP() << "no AVX-512F on this CPU";
  std::vector<double> x;
  for (double v = 0.0; v > -707.9; v -= 0.0137) x.push_back(v);
  for (int k = 0; k < 60; ++k) x.push_back(-k * 0.69314718055994530942);  // n ln2: r near 0
  for (double v : {-1e-300, -1e-17, -0.3465735902799726, -0.34657359027997270, -707.0, -707.99}) x.push_back(v);
  std::vector<double> y(x.size());
  gp_internal::ExpAvx512(x.data(), y.data(), static_cast<int>(x.size()));
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double ref = std::exp(x[i]);
    worst = std::max(worst, std::abs(y[i] - ref) / ref);
  }
  EXPECT_LT(worst, 4.5e-16);  // two ulps of the result
  // Below -708 the kernel returns 0 rather than a subnormal; odd tails are masked.
  const double tail[3] = {-708.5, -1e4, -3.0};
  double out[3] = {1.0, 1.0, 1.0};
  gp_internal::ExpAvx512(tail, out, 3);
  EXPECT_EQ(out[0], 0.0);
  EXPECT_EQ(out[1], 0.0);
  EXPECT_NEAR(out[2], std::exp(-3.0), 1e-16);
}

// The AVX-512 kernel (M = L^-1 W^1/2 in 4-row panels, 24 candidates a block) against Eigen's
// solve, with sizes that leave partial panels and blocks, candidates on training points (V*
// near 0: the subtraction sigma_f^2 - |v|^2 cancels) and far away (V* = sigma_f^2), and a large
// sigma_f (the explicit inverse's worst conditioning within the trainer's bounds).
TEST(PackedGpMomentsTest, AgreesWithPortableSolve) {
  if (!PackedGpMoments::CpuSupported()) GTEST_SKIP() << "no AVX-512F on this CPU";
  for (const auto& [n, D, sf] : {std::tuple{37, 5, 2.0}, std::tuple{4, 1, 0.5}, std::tuple{301, 12, 30.0}}) {
    SCOPED_TRACE(::testing::Message() << "n " << n << " D " << D << " sigma_f " << sf);
    Eigen::MatrixXd X, Xs;
    Eigen::VectorXd y, unused;
    RandomProblem(n, D, 51 + n, &X, &y);
    RandomProblem(53, D, 52 + n, &Xs, &unused);
    Xs.topRows(5) = X.topRows(std::min(5, n)).replicate(5, 1).topRows(5);
    Xs.row(6).setConstant(40.0);
    GpClassifierOptions options;
    options.optimize_hyperparameters = false;
    const ArdSeKernel kernel = MakeKernel(Eigen::VectorXd::LinSpaced(D, 0.7, 1.6), sf);
    auto gp = GpClassifier::Fit(X, y, options, &kernel);
    ASSERT_TRUE(gp.ok()) << gp.status();
    const GpPrediction fast = gp->Predict(Xs, GpClassifier::Backend::kAuto);
    const GpPrediction ref = gp->Predict(Xs, GpClassifier::Backend::kPortable);
    ASSERT_EQ(fast.latent_mean.size(), Xs.rows());
    const double scale = kernel.signal_variance();
    EXPECT_LT((fast.latent_mean - ref.latent_mean).cwiseAbs().maxCoeff(), 1e-11 * scale * n);
    EXPECT_LT((fast.latent_variance - ref.latent_variance).cwiseAbs().maxCoeff(), 1e-11 * scale * n);
    EXPECT_LT((fast.probability - ref.probability).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NEAR(fast.latent_variance[6], scale, 1e-12 * scale);  // far from every training point
    EXPECT_LT(fast.latent_variance[0], 0.9 * scale);             // on a training point
    EXPECT_GE(fast.latent_variance.minCoeff(), 0.0);
  }
}

// Separable, mirror-symmetric data: x and -x with opposite labels. The posterior mean is odd
// in x_0, so P = 1/2 on the line x_0 = 0; at the class centres P is near 0 / 1.
TEST(GpClassifierTest, SeparableSymmetricData) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> normal(0.0, 0.3);
  const int half = 40;
  Eigen::MatrixXd X(2 * half, 2);
  Eigen::VectorXd y(2 * half);
  for (int i = 0; i < half; ++i) {
    const double a = 2.0 + normal(rng), b = normal(rng) * 3.0;
    X.row(i) << a, b;
    X.row(half + i) << -a, b;
    y[i] = 1.0;
    y[half + i] = -1.0;
  }
  Eigen::MatrixXd Q(5, 2);
  Q << 2.0, 0.0,
      -2.0, 0.0,
       0.0, 0.0,
       0.0, 1.5,
       2.0, -1.0;
  // (a) Moderate fixed hyperparameters: confident at the class centres.
  GpClassifierOptions fixed;
  fixed.optimize_hyperparameters = false;
  Eigen::VectorXd l(2);
  l << 1.0, 3.0;
  const ArdSeKernel kernel = MakeKernel(l, 3.0);
  auto gp_fixed = GpClassifier::Fit(X, y, fixed, &kernel);
  ASSERT_TRUE(gp_fixed.ok()) << gp_fixed.status();
  const GpPrediction pf = gp_fixed->Predict(Q);
  EXPECT_GT(pf.probability[0], 0.95);
  EXPECT_LT(pf.probability[1], 0.05);
  EXPECT_NEAR(pf.probability[2], 0.5, 1e-9);
  EXPECT_NEAR(pf.probability[3], 0.5, 1e-9);
  EXPECT_GT(pf.probability[4], 0.95);
  // (b) Optimized hyperparameters: on separable data the Laplace marginal likelihood favours a
  // large sigma_f, whose latent variance keeps P below sigma(mean) — still clearly decided.
  auto gp = GpClassifier::Fit(X, y);
  ASSERT_TRUE(gp.ok()) << gp.status();
  const GpPrediction p = gp->Predict(Q);
  EXPECT_GT(p.probability[0], 0.8);
  EXPECT_LT(p.probability[1], 0.2);
  EXPECT_NEAR(p.probability[2], 0.5, 1e-6);
  EXPECT_NEAR(p.probability[3], 0.5, 1e-6);
  EXPECT_GT(p.probability[4], 0.8);
  EXPECT_NEAR(p.probability[0] + p.probability[1], 1.0, 1e-6);
  EXPECT_LT(p.probability[0], Sigmoid(p.latent_mean[0]));
  // The class-irrelevant dimension 1 gets the longer length scale (ARD).
  EXPECT_GT(gp->kernel().length_scales()[1], gp->kernel().length_scales()[0]);
  // Variance: small at the data, the prior sigma_f^2 far away from it.
  const GpPrediction far = gp->Predict(Eigen::MatrixXd::Constant(1, 2, 100.0));
  EXPECT_NEAR(far.latent_variance[0], gp->kernel().signal_variance(), 1e-9);
  EXPECT_LT(p.latent_variance[0], 0.5 * gp->kernel().signal_variance());
}

TEST(GpClassifierTest, HyperparameterSearchImprovesMarginalAndIsSeedDeterministic) {
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  RandomProblem(150, 3, 31, &X, &y);
  GpClassifierOptions fixed;
  fixed.optimize_hyperparameters = false;
  auto start = GpClassifier::Fit(X, y, fixed);
  GpClassifierOptions options;
  options.seed = 99;
  options.hyperopt_max_points = 100;  // exercise the subset path
  auto a = GpClassifier::Fit(X, y, options);
  auto b = GpClassifier::Fit(X, y, options);
  ASSERT_TRUE(start.ok() && a.ok() && b.ok());
  EXPECT_EQ(a->kernel().LogParameters(), b->kernel().LogParameters());
  EXPECT_EQ(a->Predict(X).probability, b->Predict(X).probability);
  // Full-data optimisation must beat the default start's marginal likelihood.
  options.hyperopt_max_points = 0;
  auto full = GpClassifier::Fit(X, y, options);
  ASSERT_TRUE(full.ok());
  EXPECT_GT(full->log_marginal_likelihood(), start->log_marginal_likelihood());
  // Informative dimension 0 gets a shorter length scale than pure-noise dimension 2.
  EXPECT_LT(full->kernel().length_scales()[0], full->kernel().length_scales()[2]);
}

TEST(GpClassifierTest, FromPosteriorReproducesPredictions) {
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  RandomProblem(40, 2, 41, &X, &y);
  auto gp = GpClassifier::Fit(X, y);
  ASSERT_TRUE(gp.ok());
  auto copy = GpClassifier::FromPosterior(X, gp->kernel(), gp->posterior().grad_log_lik,
                                          gp->posterior().sqrt_w, gp->posterior().L);
  ASSERT_TRUE(copy.ok()) << copy.status();
  EXPECT_EQ(copy->Predict(X).probability, gp->Predict(X).probability);
  Eigen::MatrixXd bad_L = gp->posterior().L;
  bad_L(0, 0) = -1.0;
  EXPECT_FALSE(GpClassifier::FromPosterior(X, gp->kernel(), gp->posterior().grad_log_lik,
                                           gp->posterior().sqrt_w, bad_L).ok());
}

TEST(GpClassifierTest, RejectsBadLabels) {
  Eigen::MatrixXd X = Eigen::MatrixXd::Random(6, 2);
  Eigen::VectorXd y = Eigen::VectorXd::Ones(6);
  EXPECT_EQ(GpClassifier::Fit(X, y).status().code(), absl::StatusCode::kInvalidArgument);
  y[0] = 0.0;
  EXPECT_EQ(GpClassifier::Fit(X, y).status().code(), absl::StatusCode::kInvalidArgument);
  y[0] = -1.0;
  X(1, 1) = std::nan("");
  EXPECT_EQ(GpClassifier::Fit(X, y).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace graspd::models
