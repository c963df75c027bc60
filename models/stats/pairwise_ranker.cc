#include "models/stats/pairwise_ranker.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Cholesky>

#include "absl/strings/str_cat.h"

namespace graspd::models {
namespace {

// log(1 + exp(-s)), stable for any s.
double SoftplusOfNegative(double s) { return std::max(-s, 0.0) + std::log1p(std::exp(-std::abs(s))); }

// sigma(-s) = 1 / (1 + exp(s)).
double SigmoidOfNegative(double s) {
  return s >= 0.0 ? std::exp(-s) / (1.0 + std::exp(-s)) : 1.0 / (1.0 + std::exp(s));
}

double Loss(const Eigen::MatrixXd& D, const Eigen::VectorXd& w, double l2) {
  const Eigen::VectorXd s = D * w;
  double sum = 0.0;
  for (Eigen::Index p = 0; p < s.size(); ++p) sum += SoftplusOfNegative(s[p]);
  return sum / static_cast<double>(D.rows()) + 0.5 * l2 * w.squaredNorm();
}

Eigen::MatrixXd Standardized(const Eigen::MatrixXd& X, const Eigen::VectorXd& mean, const Eigen::VectorXd& scale) {
  return (X.rowwise() - mean.transpose()).array().rowwise() / scale.transpose().array();
}

absl::StatusOr<PairwiseRanker> FitLinear(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                         const Eigen::VectorXi& groups, const PairwiseRankerOptions& options);

}  // namespace

const char* RankerFormName(RankerForm form) { return form == RankerForm::kQuadratic ? "quadratic" : "linear"; }

int QuadraticColumns(int M) { return M * (M + 3) / 2; }

Eigen::MatrixXd ExpandQuadratic(const Eigen::MatrixXd& Z) {
  const Eigen::Index M = Z.cols();
  Eigen::MatrixXd E(Z.rows(), QuadraticColumns(static_cast<int>(M)));
  E.leftCols(M) = Z;
  E.middleCols(M, M) = Z.cwiseAbs2();
  Eigen::Index c = 2 * M;
  for (Eigen::Index i = 0; i < M; ++i) {
    for (Eigen::Index j = i + 1; j < M; ++j) E.col(c++) = Z.col(i).cwiseProduct(Z.col(j));
  }
  return E;
}

Eigen::VectorXd PairwiseRanker::Score(const Eigen::MatrixXd& X) const {
  const Eigen::MatrixXd Z = Standardized(X, mean, scale);
  if (form == RankerForm::kLinear) return Z * weights;
  return ExpandQuadratic(Z.cwiseMax(-clip).cwiseMin(clip)) * weights;
}

absl::StatusOr<PairwiseRanker> FitPairwiseRanker(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                                 const Eigen::VectorXi& groups, const PairwiseRankerOptions& options) {
  if (options.form == RankerForm::kLinear) return FitLinear(X, labels, groups, options);
  if (!(options.clip > 0.0) || !std::isfinite(options.clip)) {
    return absl::InvalidArgumentError(absl::StrCat("pairwise ranker: clip must be > 0, is ", options.clip));
  }
  // z from the linear form's standardization (a linear fit computes it and checks the inputs),
  // then the linear form on e(x), whose standardization is folded into the weights.
  PairwiseRankerOptions linear = options;
  linear.form = RankerForm::kLinear;
  linear.max_iterations = 0;
  absl::StatusOr<PairwiseRanker> first = FitLinear(X, labels, groups, linear);
  if (!first.ok()) return first.status();
  const Eigen::MatrixXd Z = Standardized(X, first->mean, first->scale).cwiseMax(-options.clip).cwiseMin(options.clip);
  linear.max_iterations = options.max_iterations;
  absl::StatusOr<PairwiseRanker> on_e = FitLinear(ExpandQuadratic(Z), labels, groups, linear);
  if (!on_e.ok()) return on_e.status();
  PairwiseRanker out = *std::move(on_e);
  out.weights = out.weights.cwiseQuotient(out.scale);
  out.form = RankerForm::kQuadratic;
  out.clip = options.clip;
  out.mean = first->mean;
  out.scale = first->scale;
  return out;
}

namespace {

absl::StatusOr<PairwiseRanker> FitLinear(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                         const Eigen::VectorXi& groups, const PairwiseRankerOptions& options) {
  const Eigen::Index n = X.rows(), M = X.cols();
  if (labels.size() != n || groups.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat("pairwise ranker: ", n, " rows, ", labels.size(), " labels, ",
                                                   groups.size(), " groups"));
  }
  if (M < 1) return absl::InvalidArgumentError("pairwise ranker: no columns");
  if (!(options.l2 > 0.0) || !std::isfinite(options.l2)) {
    return absl::InvalidArgumentError(absl::StrCat("pairwise ranker: l2 must be > 0, is ", options.l2));
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (labels[i] != 0 && labels[i] != 1) {
      return absl::InvalidArgumentError(absl::StrCat("pairwise ranker: label ", i, " is ", labels[i], " (need 0 or 1)"));
    }
    for (Eigen::Index c = 0; c < M; ++c) {
      if (!std::isfinite(X(i, c))) {
        return absl::InvalidArgumentError(absl::StrCat("pairwise ranker: row ", i, " column ", c, " is ", X(i, c)));
      }
    }
  }
  // Rows of each group, in first-seen order of the groups (determinism does not depend on it:
  // the loss is a sum).
  std::map<int, std::vector<Eigen::Index>> members;
  for (Eigen::Index i = 0; i < n; ++i) members[groups[i]].push_back(i);

  PairwiseRanker out;
  out.mean = X.colwise().mean().transpose();
  // Pooled within-group sd.
  Eigen::VectorXd ss = Eigen::VectorXd::Zero(M);
  long long pairs = 0;
  for (const auto& [g, rows] : members) {
    Eigen::VectorXd group_mean = Eigen::VectorXd::Zero(M);
    long long pos = 0;
    for (Eigen::Index i : rows) {
      group_mean += X.row(i).transpose();
      pos += labels[i];
    }
    group_mean /= static_cast<double>(rows.size());
    for (Eigen::Index i : rows) ss += (X.row(i).transpose() - group_mean).cwiseAbs2();
    pairs += pos * (static_cast<long long>(rows.size()) - pos);
    if (pos > 0 && pos < static_cast<long long>(rows.size())) ++out.groups_used;
  }
  if (pairs == 0) {
    return absl::InvalidArgumentError("pairwise ranker: no group has both a positive and a negative row");
  }
  if (pairs > options.max_pairs) {
    return absl::InvalidArgumentError(
        absl::StrCat("pairwise ranker: ", pairs, " within-group pairs, more than max_pairs ", options.max_pairs));
  }
  const double dof = static_cast<double>(n - static_cast<Eigen::Index>(members.size()));
  out.scale = Eigen::VectorXd::Ones(M);
  for (Eigen::Index c = 0; c < M; ++c) {
    // A spread at rounding level (a column constant on every group, whose group means are sums
    // rounded) counts as none.
    const double sd = dof > 0.0 ? std::sqrt(ss[c] / dof) : 0.0;
    const double rounding = 1e-12 * std::max(1.0, X.col(c).cwiseAbs().maxCoeff());
    if (sd > rounding && std::isfinite(sd)) out.scale[c] = sd;
  }
  const Eigen::MatrixXd Z = (X.rowwise() - out.mean.transpose()).array().rowwise() / out.scale.transpose().array();
  Eigen::MatrixXd D(pairs, M);
  Eigen::Index p = 0;
  for (const auto& [g, rows] : members) {
    for (Eigen::Index i : rows) {
      if (labels[i] != 1) continue;
      for (Eigen::Index j : rows) {
        if (labels[j] == 0) D.row(p++) = Z.row(i) - Z.row(j);
      }
    }
  }
  out.pairs = pairs;

  // Newton with backtracking on the strictly convex L.
  Eigen::VectorXd w = Eigen::VectorXd::Zero(M);
  double loss = Loss(D, w, options.l2);
  const double inv_pairs = 1.0 / static_cast<double>(pairs);
  for (int it = 0; it < options.max_iterations; ++it) {
    const Eigen::VectorXd s = D * w;
    Eigen::VectorXd a(pairs), h(pairs);  // sigma(-s) and sigma(s) sigma(-s)
    for (Eigen::Index q = 0; q < pairs; ++q) {
      a[q] = SigmoidOfNegative(s[q]);
      h[q] = a[q] * (1.0 - a[q]);
    }
    const Eigen::VectorXd grad = -inv_pairs * (D.transpose() * a) + options.l2 * w;
    if (grad.lpNorm<Eigen::Infinity>() <= options.gradient_tolerance) break;
    Eigen::MatrixXd H = inv_pairs * (D.transpose() * h.asDiagonal() * D);
    H.diagonal().array() += options.l2;
    const Eigen::VectorXd step = H.ldlt().solve(-grad);
    double t = 1.0;
    Eigen::VectorXd next = w + step;
    double next_loss = Loss(D, next, options.l2);
    while (next_loss > loss && t > 1e-10) {
      t *= 0.5;
      next = w + t * step;
      next_loss = Loss(D, next, options.l2);
    }
    out.iterations = it + 1;
    if (!(next_loss <= loss)) break;  // no descent at machine precision: w is the minimizer
    w = next;
    loss = next_loss;
  }
  out.weights = w;
  out.loss = loss;
  return out;
}

}  // namespace
}  // namespace graspd::models
