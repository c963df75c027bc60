#include "models/gp/laplace_posterior.h"

#include <cmath>

#include <Eigen/Cholesky>

#include "absl/strings/str_cat.h"
#include "models/gp/logistic_gaussian_integral.h"

namespace graspd::models {

absl::Status LaplaceOptions::Validate() const {
  if (max_newton_iterations < 1 || !(tolerance > 0.0) || max_halvings < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "LaplaceOptions: need max_newton_iterations >= 1, tolerance > 0, max_halvings >= 0; got ",
        max_newton_iterations, ", ", tolerance, ", ", max_halvings));
  }
  return absl::OkStatus();
}

double LogSigmoid(double z) {
  // log sigma(z) = -log(1 + e^-z) = z - log(1 + e^z)
  return z >= 0.0 ? -std::log1p(std::exp(-z)) : z - std::log1p(std::exp(z));
}

namespace {

double LogLikelihood(const Eigen::VectorXd& y, const Eigen::VectorXd& f) {
  double s = 0.0;
  for (int i = 0; i < f.size(); ++i) s += LogSigmoid(y[i] * f[i]);
  return s;
}

// Psi(f) = -a^T f / 2 + log p(y | f)  (the objective of Alg. 3.1, up to a constant)
double Psi(const Eigen::VectorXd& a, const Eigen::VectorXd& f, const Eigen::VectorXd& y) {
  return -0.5 * a.dot(f) + LogLikelihood(y, f);
}

}  // namespace

absl::StatusOr<LaplacePosterior> FindLaplaceMode(const Eigen::MatrixXd& K, const Eigen::VectorXd& y,
                                                 const LaplaceOptions& options,
                                                 const Eigen::VectorXd* warm_start_a) {
  LaplacePosterior post;
  if (absl::Status s = FindLaplaceModeInPlace(K, y, options, warm_start_a, &post); !s.ok()) return s;
  return post;
}

absl::Status FindLaplaceModeInPlace(const Eigen::MatrixXd& K, const Eigen::VectorXd& y,
                                    const LaplaceOptions& options, const Eigen::VectorXd* warm_start_a,
                                    LaplacePosterior* out) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const int n = static_cast<int>(y.size());
  if (n < 1 || K.rows() != n || K.cols() != n) {
    return absl::InvalidArgumentError(absl::StrCat("FindLaplaceMode: K is ", K.rows(), " x ", K.cols(),
                                                   ", y has ", n, " entries"));
  }
  for (int i = 0; i < n; ++i) {
    if (y[i] != 1.0 && y[i] != -1.0) {
      return absl::InvalidArgumentError(absl::StrCat("FindLaplaceMode: label ", i, " is ", y[i], " (need -1 or +1)"));
    }
  }
  if (!K.allFinite()) return absl::InvalidArgumentError("FindLaplaceMode: K has non-finite entries");

  const Eigen::VectorXd t = (y.array() + 1.0) * 0.5;
  Eigen::VectorXd a = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(n);
  double psi = Psi(a, f, y);
  if (warm_start_a != nullptr && warm_start_a->size() == n && warm_start_a->allFinite()) {
    const Eigen::VectorXd f_warm = K * *warm_start_a;
    const double psi_warm = Psi(*warm_start_a, f_warm, y);
    if (psi_warm > psi) {
      a = *warm_start_a;
      f = f_warm;
      psi = psi_warm;
    }
  }

  LaplacePosterior& post = *out;
  post.converged = false;
  Eigen::VectorXd pi(n), grad(n), w(n), sw(n);
  // B is factorized in place (LLT<Ref>): after the loop its lower triangle is L at the final f.
  // One n x n buffer (the storage of out->L, reused across calls) for the whole iteration:
  // n x n allocations and their page faults otherwise dominate small fits.
  Eigen::MatrixXd B = std::move(post.L);
  B.resize(n, n);
  for (int it = 0;; ++it) {
    // Quantities at the current f: pi = sigma(f), grad = t - pi, W = pi (1 - pi).
    for (int i = 0; i < n; ++i) pi[i] = Sigmoid(f[i]);
    grad = t - pi;
    w = pi.array() * (1.0 - pi.array());
    sw = w.cwiseSqrt();
    // B = I + W^1/2 K W^1/2, L = chol(B)
    B.noalias() = sw.asDiagonal() * K * sw.asDiagonal();
    B.diagonal().array() += 1.0;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(B);
    if (llt.info() != Eigen::Success) {
      return absl::InternalError(absl::StrCat("FindLaplaceMode: B = I + W^1/2 K W^1/2 is not positive "
                                              "definite at Newton iteration ", it));
    }
    post.newton_iterations = it;
    if ((grad - a).cwiseAbs().maxCoeff() <= options.tolerance) {
      post.converged = true;
      break;
    }
    if (it == options.max_newton_iterations) break;
    // Newton step (Alg. 3.1 lines 5-8):
    //   b = W f + grad ; c = L \ (W^1/2 K b) ; a_new = b - W^1/2 L^T \ c ; f_new = K a_new
    const Eigen::VectorXd b = w.cwiseProduct(f) + grad;
    Eigen::VectorXd c = sw.cwiseProduct(K * b);
    B.triangularView<Eigen::Lower>().solveInPlace(c);
    B.triangularView<Eigen::Lower>().transpose().solveInPlace(c);
    Eigen::VectorXd a_new = b - sw.cwiseProduct(c);
    Eigen::VectorXd f_new = K * a_new;
    double psi_new = Psi(a_new, f_new, y);
    // Step halving: a_new <- (a + a_new) / 2 while Psi decreases. Near the mode the change of
    // Psi is below its rounding (|Psi| * 1e-16), so a step within that slack is accepted.
    const double slack = 1e-12 * (1.0 + std::abs(psi));
    for (int h = 0; h < options.max_halvings && !(psi_new >= psi - slack); ++h) {
      a_new = 0.5 * (a + a_new);
      f_new = 0.5 * (f + f_new);  // = K a_new, linear in a
      psi_new = Psi(a_new, f_new, y);
    }
    if (!(psi_new >= psi - slack)) break;  // no ascent direction left: keep (a, f) and its L
    a = a_new;
    f = f_new;
    psi = psi_new;
  }
  post.f = f;
  post.a = a;
  post.grad_log_lik = grad;
  post.sqrt_w = sw;
  B.triangularView<Eigen::StrictlyUpper>().setZero();
  post.L = std::move(B);
  post.log_lik = LogLikelihood(y, f);
  // log q(y | X, theta) = -a^T f / 2 + log p(y | f) - sum_i log L_ii
  post.log_marginal = psi - post.L.diagonal().array().log().sum();
  return absl::OkStatus();
}

}  // namespace graspd::models
