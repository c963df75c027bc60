#include "models/gp/gp_classifier.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include <LBFGSB.h>

#include "absl/strings/str_cat.h"
#include "models/gp/laplace_marginal_gradient.h"
#include "models/gp/logistic_gaussian_integral.h"

namespace graspd::models {

absl::Status GpClassifierOptions::Validate() const {
  if (restarts < 1 || max_lbfgs_iterations < 1 || hyperopt_max_points < 0 || screen_starts < 0 ||
      !(lbfgs_relative_tolerance >= 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "GpClassifierOptions: need restarts >= 1, max_lbfgs_iterations >= 1, hyperopt_max_points "
        ">= 0, screen_starts >= 0, lbfgs_relative_tolerance >= 0; got ", restarts, ", ",
        max_lbfgs_iterations, ", ", hyperopt_max_points, ", ", screen_starts, ", ", lbfgs_relative_tolerance));
  }
  if (!(min_length_scale_factor > 0.0) || !(max_length_scale_factor > min_length_scale_factor) ||
      !(min_signal_sd > 0.0) || !(max_signal_sd > min_signal_sd)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "GpClassifierOptions: need 0 < min < max for length-scale factors and signal sd; got [",
        min_length_scale_factor, ", ", max_length_scale_factor, "] and [", min_signal_sd, ", ",
        max_signal_sd, "]"));
  }
  return laplace.Validate();
}

namespace {

// f(theta) = -log q(y | X, theta), grad = -d log q / d theta, for LBFGS++. Never throws;
// remembers the best point it has seen (the solver may throw after improving on it).
class NegLogMarginal {
 public:
  NegLogMarginal(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const LaplaceOptions& laplace)
      : X_(X), y_(y), laplace_(laplace) {}

  double operator()(const Eigen::VectorXd& theta, Eigen::VectorXd& grad) {
    ++evaluations_;
    grad.setZero(theta.size());
    absl::StatusOr<ArdSeKernel> kernel = ArdSeKernel::FromLogParameters(theta);
    if (!kernel.ok()) return std::numeric_limits<double>::infinity();
    // K_, post_ and scratch_ keep their n x n storage across evaluations; the previous
    // evaluation's a warm-starts Newton's iteration.
    kernel->GramInto(X_, &K_);
    const bool warm = post_.a.size() == y_.size();
    if (!FindLaplaceModeInPlace(K_, y_, laplace_, warm ? &post_.a : nullptr, &post_).ok() ||
        !std::isfinite(post_.log_marginal)) {
      post_.a.resize(0);
      return std::numeric_limits<double>::infinity();
    }
    grad = -LaplaceLogMarginalGradient(*kernel, X_, K_, post_, &scratch_);
    const double value = -post_.log_marginal;
    if (value < best_value_ && grad.allFinite()) {
      best_value_ = value;
      best_theta_ = theta;
    }
    return value;
  }

  double best_value() const { return best_value_; }
  const Eigen::VectorXd& best_theta() const { return best_theta_; }
  int evaluations() const { return evaluations_; }

 private:
  const Eigen::MatrixXd& X_;
  const Eigen::VectorXd& y_;
  LaplaceOptions laplace_;
  Eigen::MatrixXd K_;
  LaplacePosterior post_;
  LaplaceGradientScratch scratch_;
  double best_value_ = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_theta_;
  int evaluations_ = 0;
};

}  // namespace

absl::StatusOr<GpClassifier> GpClassifier::Fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                               const GpClassifierOptions& options,
                                               const ArdSeKernel* initial_kernel) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const int n = static_cast<int>(X.rows());
  const int D = static_cast<int>(X.cols());
  if (n < 2 || D < 1 || y.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat("GpClassifier::Fit: X is ", n, " x ", D, ", y has ",
                                                   y.size(), " entries (need n >= 2, D >= 1)"));
  }
  if (!X.allFinite()) return absl::InvalidArgumentError("GpClassifier::Fit: X has non-finite entries");
  int positives = 0;
  for (int i = 0; i < n; ++i) {
    if (y[i] != 1.0 && y[i] != -1.0) {
      return absl::InvalidArgumentError(absl::StrCat("GpClassifier::Fit: label ", i, " is ", y[i], " (need -1 or +1)"));
    }
    positives += y[i] > 0.0;
  }
  if (positives == 0 || positives == n) {
    return absl::InvalidArgumentError(absl::StrCat("GpClassifier::Fit: one class only (", positives,
                                                   " of ", n, " labels are +1)"));
  }
  if (initial_kernel != nullptr && initial_kernel->dimension() != D) {
    return absl::InvalidArgumentError(absl::StrCat("GpClassifier::Fit: initial kernel has dimension ",
                                                   initial_kernel->dimension(), ", X has ", D, " columns"));
  }

  // Data scale per input dimension (guarded against constant columns).
  const Eigen::RowVectorXd mean = X.colwise().mean();
  Eigen::VectorXd sd = ((X.rowwise() - mean).array().square().colwise().sum() / n).sqrt().transpose();
  for (int d = 0; d < D; ++d) {
    if (!(sd[d] > 1e-12)) sd[d] = 1.0;
  }
  Eigen::VectorXd theta0(D + 1);
  if (initial_kernel != nullptr) {
    theta0 = initial_kernel->LogParameters();
  } else {
    theta0.head(D) = sd.array().log().matrix();
    theta0[D] = std::log(2.0);
  }

  GpClassifier gp;
  Eigen::VectorXd theta = theta0;
  if (options.optimize_hyperparameters) {
    std::mt19937_64 rng(options.seed);
    // Seeded subset for the search (both classes are kept in it by re-drawing if needed).
    std::vector<int> subset(n);
    std::iota(subset.begin(), subset.end(), 0);
    if (options.hyperopt_max_points > 0 && n > options.hyperopt_max_points) {
      for (int attempt = 0;; ++attempt) {
        std::shuffle(subset.begin(), subset.end(), rng);
        int pos = 0;
        for (int i = 0; i < options.hyperopt_max_points; ++i) pos += y[subset[i]] > 0.0;
        if ((pos > 0 && pos < options.hyperopt_max_points) || attempt == 100) break;
      }
      subset.resize(options.hyperopt_max_points);
      std::sort(subset.begin(), subset.end());
    }
    const int m = static_cast<int>(subset.size());
    Eigen::MatrixXd Xs(m, D);
    Eigen::VectorXd ys(m);
    for (int i = 0; i < m; ++i) {
      Xs.row(i) = X.row(subset[i]);
      ys[i] = y[subset[i]];
    }
    int sub_pos = static_cast<int>((ys.array() > 0.0).count());
    if (sub_pos == 0 || sub_pos == m) {  // pathological: fall back to all points
      Xs = X;
      ys = y;
    }

    Eigen::VectorXd lb(D + 1), ub(D + 1);
    lb.head(D) = (sd * options.min_length_scale_factor).array().log().matrix();
    ub.head(D) = (sd * options.max_length_scale_factor).array().log().matrix();
    lb[D] = std::log(options.min_signal_sd);
    ub[D] = std::log(options.max_signal_sd);

    LBFGSpp::LBFGSBParam<double> param;
    param.m = 6;
    param.max_iterations = options.max_lbfgs_iterations;
    param.epsilon = 1e-5 * static_cast<double>(ys.size());  // -log q is a sum over points
    param.epsilon_rel = 0.0;
    param.past = 1;
    param.delta = options.lbfgs_relative_tolerance;
    param.max_linesearch = 30;

    // Candidate starts: 0 = theta0; then screen_starts seeded random perturbations.
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::vector<Eigen::VectorXd> candidates = {theta0.cwiseMax(lb).cwiseMin(ub)};
    for (int c = 0; c < options.screen_starts; ++c) {
      Eigen::VectorXd start(D + 1);
      for (int d = 0; d < D; ++d) start[d] = theta0[d] + (3.0 * u01(rng) - 1.5);
      start[D] = std::log(0.5) + u01(rng) * (std::log(10.0) - std::log(0.5));
      candidates.push_back(start.cwiseMax(lb).cwiseMin(ub));
    }
    // Screen the random candidates by log q (one Laplace mode each, no gradient).
    std::vector<std::pair<double, int>> screened;  // (-log q, candidate index)
    for (int c = 1; c < static_cast<int>(candidates.size()); ++c) {
      absl::StatusOr<ArdSeKernel> k = ArdSeKernel::FromLogParameters(candidates[c]);
      if (!k.ok()) continue;
      absl::StatusOr<LaplacePosterior> post = FindLaplaceMode(k->Gram(Xs), ys, options.laplace);
      if (post.ok() && std::isfinite(post->log_marginal)) screened.push_back({-post->log_marginal, c});
    }
    std::stable_sort(screened.begin(), screened.end());
    std::vector<int> runs = {0};
    for (int r = 0; r + 1 < options.restarts && r < static_cast<int>(screened.size()); ++r) {
      runs.push_back(screened[r].second);
    }

    double best_value = std::numeric_limits<double>::infinity();
    Eigen::VectorXd best_theta = candidates[0];
    for (std::size_t r = 0; r < runs.size(); ++r) {
      const int c = runs[r];
      NegLogMarginal objective(Xs, ys, options.laplace);
      Eigen::VectorXd x = candidates[c];
      double fx = 0.0;
      try {
        LBFGSpp::LBFGSBSolver<double> solver(param);
        solver.minimize(objective, x, fx, lb, ub);
      } catch (const std::exception&) {
        // Line-search failures (flat or noisy objective near the optimum) end this start;
        // the best point it evaluated is kept below.
      }
      gp.evaluations_ += objective.evaluations();
      if (options.progress) {
        // The final Laplace fit on all points counts as one more start.
        const double done = static_cast<double>(r + 1) / static_cast<double>(runs.size() + 1);
        options.progress(std::min(0.999, done));
      }
      if (objective.best_value() < best_value) {
        best_value = objective.best_value();
        best_theta = objective.best_theta();
      }
    }
    if (!std::isfinite(best_value)) {
      return absl::InternalError("GpClassifier::Fit: no hyperparameter start gave a finite marginal likelihood");
    }
    theta = best_theta;
  }

  absl::StatusOr<ArdSeKernel> kernel = ArdSeKernel::FromLogParameters(theta);
  if (!kernel.ok()) return kernel.status();
  const Eigen::MatrixXd K = kernel->Gram(X);
  absl::StatusOr<LaplacePosterior> post = FindLaplaceMode(K, y, options.laplace);
  if (!post.ok()) return post.status();
  gp.X_ = X;
  gp.kernel_ = *kernel;
  gp.posterior_ = *std::move(post);
  gp.Pack();
  if (options.progress) options.progress(1.0);
  return gp;
}

absl::StatusOr<GpClassifier> GpClassifier::FromPosterior(const Eigen::MatrixXd& X, const ArdSeKernel& kernel,
                                                         const Eigen::VectorXd& grad_log_lik,
                                                         const Eigen::VectorXd& sqrt_w,
                                                         const Eigen::MatrixXd& L) {
  const int n = static_cast<int>(X.rows());
  if (n < 1 || X.cols() != kernel.dimension() || grad_log_lik.size() != n || sqrt_w.size() != n ||
      L.rows() != n || L.cols() != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "GpClassifier::FromPosterior: sizes disagree (X ", n, " x ", X.cols(), ", kernel dimension ",
        kernel.dimension(), ", grad ", grad_log_lik.size(), ", sqrt_w ", sqrt_w.size(), ", L ",
        L.rows(), " x ", L.cols(), ")"));
  }
  if (!X.allFinite() || !grad_log_lik.allFinite() || !sqrt_w.allFinite() || !L.allFinite()) {
    return absl::InvalidArgumentError("GpClassifier::FromPosterior: non-finite parameters");
  }
  if (!(L.diagonal().array() > 0.0).all() || (sqrt_w.array() < 0.0).any()) {
    return absl::InvalidArgumentError(
        "GpClassifier::FromPosterior: L needs a positive diagonal and sqrt_w must be >= 0");
  }
  GpClassifier gp;
  gp.X_ = X;
  gp.kernel_ = kernel;
  gp.posterior_.grad_log_lik = grad_log_lik;
  gp.posterior_.sqrt_w = sqrt_w;
  gp.posterior_.L = L.triangularView<Eigen::Lower>();
  gp.posterior_.converged = true;
  gp.Pack();
  return gp;
}

void GpClassifier::Pack() {
  if (PackedGpMoments::CpuSupported()) {
    packed_ = PackedGpMoments(X_, kernel_, posterior_.grad_log_lik, posterior_.sqrt_w, posterior_.L);
  }
}

GpPrediction GpClassifier::Predict(const Eigen::MatrixXd& Xs, Backend backend) const {
  const int m = static_cast<int>(Xs.rows());
  GpPrediction out;
  if (m == 0) {
    out.probability.resize(0);
    out.latent_mean.resize(0);
    out.latent_variance.resize(0);
    return out;
  }
  if (backend == Backend::kAuto && !packed_.empty()) {
    packed_.Compute(Xs, &out.latent_mean, &out.latent_variance);
  } else {
    // K*^T (n x m) = K(X, X*)
    const Eigen::MatrixXd Kst = kernel_.Cross(X_, Xs);
    // f* = K* grad log p(y | f-hat)
    out.latent_mean = Kst.transpose() * posterior_.grad_log_lik;
    // V = L \ (W^1/2 K*^T); V* = k(x*, x*) - colsum(V .* V)
    Eigen::MatrixXd V = posterior_.sqrt_w.asDiagonal() * Kst;
    posterior_.L.triangularView<Eigen::Lower>().solveInPlace(V);
    out.latent_variance =
        (kernel_.signal_variance() - V.colwise().squaredNorm().array()).cwiseMax(0.0).matrix().transpose();
  }
  out.probability.resize(m);
  for (int i = 0; i < m; ++i) {
    out.probability[i] = LogisticGaussianIntegral(out.latent_mean[i], out.latent_variance[i]);
  }
  return out;
}

}  // namespace graspd::models
