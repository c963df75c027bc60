#include "models/metric/kde_ranker.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"

namespace graspd::models {

absl::Status KdeOptions::Validate() const {
  if (k < 1) return absl::InvalidArgumentError(absl::StrCat("KdeOptions: k must be >= 1, got ", k));
  if (cross_validate && (cv_grid_points < 2 || !(cv_min_factor > 0.0) || !(cv_max_factor > cv_min_factor))) {
    return absl::InvalidArgumentError(absl::StrCat(
        "KdeOptions: cross-validation needs cv_grid_points >= 2 and 0 < cv_min_factor < "
        "cv_max_factor; got ", cv_grid_points, ", ", cv_min_factor, ", ", cv_max_factor));
  }
  if (!(relative_floor >= 0.0) || !(absolute_floor > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "KdeOptions: need relative_floor >= 0 and absolute_floor > 0; got ", relative_floor,
        ", ", absolute_floor));
  }
  if (!(input_floor >= 0.0) || !std::isfinite(input_floor)) {
    return absl::InvalidArgumentError(
        absl::StrCat("KdeOptions: input_floor must be finite and >= 0, got ", input_floor));
  }
  return absl::OkStatus();
}

namespace {
constexpr double kLog2Pi = 1.8378770664093454835606594728112;  // log(2 pi)
}  // namespace

absl::StatusOr<KdeRanker> KdeRanker::Build(const Eigen::MatrixXd& positives,
                                           const Eigen::VectorXd& metric_diagonal, int k) {
  absl::StatusOr<MetricNeighbourIndex> index = MetricNeighbourIndex::Create(positives, metric_diagonal);
  if (!index.ok()) return index.status();
  if (index->active_dimensions().empty()) {
    return absl::InvalidArgumentError("KdeRanker: the metric diagonal has no positive entry");
  }
  KdeRanker r;
  r.index_ = *std::move(index);
  r.k_ = k;
  return r;
}

absl::StatusOr<KdeRanker> KdeRanker::Fit(const Eigen::MatrixXd& positives,
                                         const Eigen::VectorXd& metric_diagonal,
                                         const KdeOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const int n = static_cast<int>(positives.rows());
  if (n < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("KdeRanker::Fit: need at least 2 positive demonstrations, got ", n));
  }
  absl::StatusOr<KdeRanker> built = Build(positives, metric_diagonal, options.k);
  if (!built.ok()) return built.status();
  KdeRanker r = *std::move(built);
  const RowMatrixXd& Z = r.index_.embedded_references();
  const int A = static_cast<int>(Z.cols());

  // Rule bandwidths from the sample sd of each embedded dimension.
  const Eigen::RowVectorXd mean = Z.colwise().mean();
  const Eigen::VectorXd sd =
      ((Z.rowwise() - mean).array().square().colwise().sum() / (n - 1)).sqrt().transpose();
  const double factor = options.rule == BandwidthRule::kSilverman
                            ? std::pow(4.0 / ((A + 2.0) * n), 1.0 / (A + 4.0))
                            : std::pow(static_cast<double>(n), -1.0 / (A + 4.0));
  const Eigen::VectorXd h_rule = factor * sd;
  // Floor relative to the median of the non-degenerate rule bandwidths: with sparse histogram
  // features most dimensions can be constant over the positives, and a median over all of them
  // would be ~0, leaving h = absolute_floor and log-likelihoods of -1e12 for any query that
  // differs in one such dimension (seen on the generated task data).
  std::vector<double> sorted;
  for (int d = 0; d < A; ++d) {
    if (h_rule[d] > options.absolute_floor) sorted.push_back(h_rule[d]);
  }
  double median = 0.0;
  if (!sorted.empty()) {
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    median = sorted[sorted.size() / 2];
  }
  const double floor = std::max(options.absolute_floor, options.relative_floor * median);
  // Per-dimension floor in input units (header): h_d >= input_floor * sqrt(m_d).
  Eigen::VectorXd dimension_floor = Eigen::VectorXd::Constant(A, floor);
  const std::vector<int>& active = r.index_.active_dimensions();
  for (int c = 0; c < A; ++c) {
    dimension_floor[c] = std::max(floor, options.input_floor * std::sqrt(metric_diagonal[active[c]]));
  }

  auto bandwidth_for = [&](double c) { return (c * h_rule).cwiseMax(dimension_floor).eval(); };

  if (options.cross_validate) {
    // Leave-one-out: each demonstration against its k nearest other demonstrations.
    const int kk = std::min(options.k, n - 1);
    const NeighbourTable nb = r.index_.Search(positives, kk + 1);
    Eigen::MatrixXi others(n, kk);
    for (int i = 0; i < n; ++i) {
      int c = 0;
      for (int j = 0; j < nb.k() && c < kk; ++j) {
        if (nb.index(i, j) != i) others(i, c++) = nb.index(i, j);
      }
      // i itself was not among the k+1 (duplicates at distance 0): the first kk are others.
    }
    double best_score = -std::numeric_limits<double>::infinity();
    double best_c = 1.0;
    for (int g = 0; g < options.cv_grid_points; ++g) {
      const double t = static_cast<double>(g) / (options.cv_grid_points - 1);
      const double c = options.cv_min_factor * std::pow(options.cv_max_factor / options.cv_min_factor, t);
      const double score = LogLikelihoodFromNeighbours(Z, Z, others, bandwidth_for(c)).sum();
      if (score > best_score) {
        best_score = score;
        best_c = c;
      }
    }
    r.cv_factor_ = best_c;
  }
  r.h_active_ = bandwidth_for(r.cv_factor_);
  r.bandwidths_ = Eigen::VectorXd::Zero(metric_diagonal.size());
  for (int c = 0; c < A; ++c) r.bandwidths_[r.index_.active_dimensions()[c]] = r.h_active_[c];
  return r;
}

absl::StatusOr<KdeRanker> KdeRanker::FromParameters(const Eigen::MatrixXd& positives,
                                                    const Eigen::VectorXd& metric_diagonal,
                                                    const Eigen::VectorXd& bandwidths, int k) {
  if (k < 1) return absl::InvalidArgumentError(absl::StrCat("KdeRanker: k must be >= 1, got ", k));
  if (bandwidths.size() != metric_diagonal.size()) {
    return absl::InvalidArgumentError(absl::StrCat("KdeRanker::FromParameters: ", bandwidths.size(),
                                                   " bandwidths for ", metric_diagonal.size(),
                                                   " dimensions"));
  }
  absl::StatusOr<KdeRanker> built = Build(positives, metric_diagonal, k);
  if (!built.ok()) return built.status();
  KdeRanker r = *std::move(built);
  const std::vector<int>& active = r.index_.active_dimensions();
  r.h_active_.resize(static_cast<int>(active.size()));
  r.bandwidths_ = Eigen::VectorXd::Zero(bandwidths.size());
  for (int c = 0; c < static_cast<int>(active.size()); ++c) {
    const double h = bandwidths[active[c]];
    if (!std::isfinite(h) || !(h > 0.0)) {
      return absl::InvalidArgumentError(absl::StrCat("KdeRanker::FromParameters: bandwidth of active "
                                                     "dimension ", active[c], " is ", h));
    }
    r.h_active_[c] = h;
    r.bandwidths_[active[c]] = h;
  }
  return r;
}

Eigen::VectorXd KdeRanker::LogLikelihoodFromNeighbours(const RowMatrixXd& Zq,
                                                       const RowMatrixXd& Zref,
                                                       const Eigen::MatrixXi& neighbours,
                                                       const Eigen::VectorXd& h) {
  const int m = static_cast<int>(Zq.rows());
  const int kk = static_cast<int>(neighbours.cols());
  const int A = static_cast<int>(h.size());
  const Eigen::RowVectorXd inv_h = h.cwiseInverse().transpose();
  // Normalizer of N(.; x, Sigma) with Sigma = diag(h^2): -sum_d log h_d - (A/2) log(2 pi),
  // and the 1/k of Eq. 1.
  const double log_norm = -h.array().log().sum() - 0.5 * A * kLog2Pi - std::log(static_cast<double>(kk));
  Eigen::VectorXd out(m);
  Eigen::VectorXd e(kk);
  // The neighbour rows of query q + kAhead are requested while q is evaluated (they are
  // scattered over the references, usually outside L2).
  constexpr int kAhead = 2;
  const std::size_t row_bytes = static_cast<std::size_t>(Zref.cols()) * sizeof(double);
  const auto prefetch_rows = [&](int q) {
    for (int j = 0; j < kk; ++j) {
      const char* p = reinterpret_cast<const char*>(Zref.data() + static_cast<std::ptrdiff_t>(neighbours(q, j)) * Zref.cols());
      for (std::size_t byte = 0; byte < row_bytes; byte += 64) __builtin_prefetch(p + byte);
    }
  };
  for (int q = 0; q < std::min(kAhead, m); ++q) prefetch_rows(q);
  for (int q = 0; q < m; ++q) {
    if (q + kAhead < m) prefetch_rows(q + kAhead);
    // e_j = -1/2 |(z* - z_j) ./ h|^2
    for (int j = 0; j < kk; ++j) {
      e[j] = -0.5 * ((Zq.row(q) - Zref.row(neighbours(q, j))).cwiseProduct(inv_h)).squaredNorm();
    }
    // log sum_j exp(e_j) = e_max + log sum_j exp(e_j - e_max)
    const double e_max = e.maxCoeff();
    out[q] = e_max + std::log((e.array() - e_max).exp().sum()) + log_norm;
  }
  return out;
}

Eigen::VectorXd KdeRanker::LogLikelihood(const Eigen::MatrixXd& Q) const {
  return LogLikelihoodFromTable(Q, index_.Search(Q, k_));
}

Eigen::VectorXd KdeRanker::LogLikelihoodFromTable(const Eigen::MatrixXd& Q, const NeighbourTable& nb) const {
  return LogLikelihoodFromEmbedded(index_.Embed(Q), nb);
}

Eigen::VectorXd KdeRanker::LogLikelihoodFromEmbedded(const RowMatrixXd& Zq, const NeighbourTable& nb) const {
  return LogLikelihoodFromNeighbours(Zq, index_.embedded_references(), nb.index, h_active_);
}

Eigen::VectorXd KdeRanker::LogLikelihoodFromRows(const RowMatrixXd& Zq, const RowMatrixXd& references,
                                                 const Eigen::MatrixXi& rows) const {
  return LogLikelihoodFromNeighbours(Zq, references, rows, h_active_);
}

}  // namespace graspd::models
