#pragma once
// Kernel density ranking of grasps against the positive demonstrations of a task
// (paper 002 §2, Eq. 1):
//   p(x* | X_t) = (1/k) sum_{x in X_k} N(x*; x, Sigma),  Sigma = diag(h_1^2, ..., h_A^2),
// where X_k are the k nearest demonstrations to x* in the learned LMNN metric (Eq. 2).
// Everything lives in the embedded space z(x)_d = sqrt(m_d) x_d over the A active dimensions
// (m_d > 0); dimensions LMNN switched off carry no information and are not part of the
// density (so it is a density over the active subspace).
// Log-likelihood, evaluated stably with log-sum-exp:
//   log p = LSE_j( -1/2 sum_d ((z*_d - z_jd) / h_d)^2 ) - log k - sum_d log h_d - (A/2) log(2 pi).
// Bandwidth (documented rule): per active dimension d, with s_d the sample standard deviation
// of z_d over the n positive demonstrations and A the active dimension count,
//   Silverman: h_d = s_d (4 / ((A + 2) n))^(1 / (A + 4))
//   Scott:     h_d = s_d n^(-1 / (A + 4))
// optionally times a global factor c chosen by leave-one-out cross-validation (maximum of
// sum_i log p_{-i}(z_i) over a log-spaced grid of c, each demonstration scored against its k
// nearest *other* demonstrations). Floor: h_d >= max(absolute_floor, relative_floor *
// median{rule h_d : rule h_d > absolute_floor}) so a dimension that is constant over the
// demonstrations does not give a degenerate kernel (the median skips such dimensions: sparse
// histogram features can make most of them constant). Optional input floor (our addition):
// h_d >= input_floor * sqrt(m_d), i.e. the kernel's sd in the input space is at least
// input_floor units (standard deviations of a standardized column, the fraction itself of a
// histogram bin). Why: with few demonstrations most sparse histogram dimensions (FPFH words,
// colour bins) are constant over the positives and sit at the global floor: 58 of the 104
// bandwidths of the shipped cap model at 0.024 (50-63 of the active ones on every shipped
// model). A query that differs there (a colour no demonstration had) then scores
// log p ~ -(dz / floor)^2 / 2 per dimension, thousands below every other candidate: a held-out
// pen's black cap put every grasp on the cap last (bench/README "The KDE's bandwidth floor").
// In input units the floor says how finely the density may resolve a feature at all, whatever
// the demonstrations happened to show.
// Batched: the neighbour search is one matrix product per block of queries.
//
// Copyable value type.

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/metric/metric_neighbour_index.h"

namespace graspd::models {

enum class BandwidthRule { kSilverman, kScott };

struct KdeOptions {
  int k = 5;                             ///< neighbours in Eq. 1
  BandwidthRule rule = BandwidthRule::kSilverman;
  bool cross_validate = false;           ///< choose the factor c by leave-one-out
  int cv_grid_points = 25;               ///< log-spaced factors in [cv_min_factor, cv_max_factor]
  double cv_min_factor = 0.1;
  double cv_max_factor = 10.0;
  double relative_floor = 0.25;          ///< fraction of the median non-degenerate rule bandwidth
  double absolute_floor = 1e-6;          ///< in embedded units
  double input_floor = 0.0;              ///< h_d >= input_floor * sqrt(m_d) (input units); 0 = off

  absl::Status Validate() const;
};

class KdeRanker {
 public:
  KdeRanker() = default;

  /// @param positives standardized feature rows of the task's positive demonstrations (n >= 2)
  /// @param metric_diagonal LMNN diagonal m (at least one entry > 0)
  static absl::StatusOr<KdeRanker> Fit(const Eigen::MatrixXd& positives,
                                       const Eigen::VectorXd& metric_diagonal,
                                       const KdeOptions& options = {});

  /// Rebuilds a fitted ranker from stored parameters (model files): `bandwidths` as returned
  /// by bandwidths() (entries of inactive dimensions are ignored).
  static absl::StatusOr<KdeRanker> FromParameters(const Eigen::MatrixXd& positives,
                                                  const Eigen::VectorXd& metric_diagonal,
                                                  const Eigen::VectorXd& bandwidths, int k);

  /// log p(x* | X_t) for every row of Q. @pre Q.cols() == dimension().
  Eigen::VectorXd LogLikelihood(const Eigen::MatrixXd& Q) const;

  /// Same, given the k() nearest references of every row of Q in this ranker's reference
  /// order (positions in `positives`), e.g. from a shared MetricNeighbourIndex::SearchWithSubset.
  Eigen::VectorXd LogLikelihoodFromTable(const Eigen::MatrixXd& Q, const NeighbourTable& nb) const;
  /// Same, for queries already embedded in this ranker's metric (index().Embed(Q), or the
  /// embedding of any index with the same metric diagonal).
  Eigen::VectorXd LogLikelihoodFromEmbedded(const RowMatrixXd& Zq, const NeighbourTable& nb) const;
  /// Same, with the neighbours given as rows of another copy of the embedded demonstrations
  /// (e.g. the k-NN filter's index, whose rows the neighbour search has just read): row q of
  /// `rows` holds k() indices into `references`, rows embedded in this ranker's metric.
  Eigen::VectorXd LogLikelihoodFromRows(const RowMatrixXd& Zq, const RowMatrixXd& references,
                                        const Eigen::MatrixXi& rows) const;

  /// h_d per original dimension in embedded units (0 for inactive dimensions).
  const Eigen::VectorXd& bandwidths() const { return bandwidths_; }
  double cv_factor() const { return cv_factor_; }  ///< c (1 without cross-validation)
  int k() const { return k_; }
  int dimension() const { return index_.dimension(); }
  const MetricNeighbourIndex& index() const { return index_; }

 private:
  // log p for embedded queries given their neighbour table, with active-space bandwidths h.
  static Eigen::VectorXd LogLikelihoodFromNeighbours(const RowMatrixXd& Zq,
                                                     const RowMatrixXd& Zref,
                                                     const Eigen::MatrixXi& neighbours,
                                                     const Eigen::VectorXd& h);
  static absl::StatusOr<KdeRanker> Build(const Eigen::MatrixXd& positives,
                                         const Eigen::VectorXd& metric_diagonal, int k);

  MetricNeighbourIndex index_;
  Eigen::VectorXd bandwidths_;   // per original dimension
  Eigen::VectorXd h_active_;     // per active dimension
  double cv_factor_ = 1.0;
  int k_ = 5;
};

}  // namespace graspd::models
