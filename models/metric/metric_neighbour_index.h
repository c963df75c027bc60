#pragma once
// Exact k-nearest-neighbour search in a learned diagonal metric (paper 002 Eq. 2):
//   D_M(q, x) = sum_d m_d (q_d - x_d)^2 = |z(q) - z(x)|^2,  z(x)_d = sqrt(m_d) x_d.
// Only the active dimensions (m_d > 0) are stored: a dimension LMNN drove to zero adds
// nothing to any distance, so dropping it is exact and saves work.
// Queries are batched: the squared distances of a block of 16 queries to every reference
// come from one blocked matrix product in single precision (|z_q|^2 + |z_x|^2 - 2 z_q . z_x;
// PackedReferences: AMX tiles with bfloat16 inner products, AVX-512 or AVX2, whichever the
// CPU has; the bfloat16 pass only widens e_q below, so it selects a few more candidates). Per query, two vectorized passes
// over its column of float distances select the candidates (column_scan.h):
//   1. lane minima: l_j = min over i = j (mod 64) of d_i; T' = k-th smallest l_j. The l_j are
//      k distinct entries, so T' >= T, the k-th smallest float distance;
//   2. candidates = { i : d_i <= T' + 2 e_q } (usually about k of them).
// Exact despite float: e_q = c (|z_q|^2 + max_x |z_x|^2) + c_abs bounds the float error of every
// distance of query q (PackedReferences::ErrorBoundFactor). k references have true distance
// <= T + e_q, so the k-th true distance is <= T + e_q, and the float value of each true
// k-nearest is <= T + 2 e_q <= T' + 2 e_q: all of them are candidates. The candidates are
// recomputed in double (SquaredDistance, a fixed summation order) and the k smallest by
// (double distance, index) returned: the same neighbours, order and values as a brute-force
// double search. (k > 64: T' = +inf and every reference is a candidate.)
// With exactly k candidates they are the k nearest as a set (every reference whose true
// distance ties the k-th is a candidate too), so NeighbourOrder::kSet skips their recompute.
//
// Copyable value type.

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "models/linalg/packed_distances.h"
#include "models/linalg/pairwise_distances.h"

namespace graspd::models {

/// Row-major double matrix: one embedded point per contiguous row (neighbour lookups read rows).
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Largest |embedded value| (sqrt(m_d) x_d) the float first pass of the search takes: squared
/// distances over thousands of dimensions then stay far below float's 3.4e38. Create rejects
/// references beyond it; queries beyond it are the caller's to reject (TaskPredictor::Predict).
inline constexpr double kMaxEmbeddedMagnitude = 1e15;

/// Neighbours of a batch of queries: row q holds the k nearest references, ascending.
struct NeighbourTable {
  Eigen::MatrixXi index;            ///< queries x k reference row indices
  Eigen::MatrixXd squared_distance; ///< queries x k values of D_M (double, exact)
  int k() const { return static_cast<int>(index.cols()); }
};

/// What a search returns in its whole-index table (*all of SearchEmbeddedWithSubset).
enum class NeighbourOrder {
  /// Ascending by (double distance, index), with the exact double distances.
  kExact,
  /// The same k references as kExact (ties at the k-th place resolved the same way), in an
  /// unspecified order; squared_distance is left with 0 columns. For callers that only count
  /// the neighbours (a k-NN vote that cannot tie): a query whose candidates are exactly k
  /// (the usual case) needs no exact recompute.
  kSet,
};

class MetricNeighbourIndex {
 public:
  MetricNeighbourIndex() = default;

  /// @param X reference rows (n x D), @param metric_diagonal m (D, all >= 0, finite).
  /// @param kernel distance kernel (kAuto: the fastest the CPU runs; tests force the others).
  static absl::StatusOr<MetricNeighbourIndex> Create(const Eigen::MatrixXd& X,
                                                     const Eigen::VectorXd& metric_diagonal,
                                                     DistanceKernel kernel = DistanceKernel::kAuto);

  /// The min(k, size()) nearest references of every row of Q (m x D). @pre Q.cols() == dimension().
  NeighbourTable Search(const Eigen::MatrixXd& Q, int k) const;

  /// One pass for two searches sharing the distance computation: the min(k, size()) nearest
  /// references into *all, and the min(k_subset, subset.size()) nearest among the rows
  /// `subset` into *in_subset (its indices are positions in `subset`). Same results as Search
  /// on the whole index and on an index of the subset rows. @pre subset entries in [0, size()).
  void SearchWithSubset(const Eigen::MatrixXd& Q, int k, const std::vector<int>& subset, int k_subset,
                        NeighbourTable* all, NeighbourTable* in_subset) const;

  /// SearchWithSubset on queries already embedded (Zq = Embed(Q)); an index with the same
  /// metric diagonal embeds identically, so one embedding can serve several indexes.
  /// @param all_order kSet: *all holds each query's k nearest in any order, no distances.
  void SearchEmbeddedWithSubset(const RowMatrixXd& Zq, int k, const std::vector<int>& subset, int k_subset,
                                NeighbourTable* all, NeighbourTable* in_subset,
                                NeighbourOrder all_order = NeighbourOrder::kExact) const;

  /// z(Q) restricted to the active dimensions (m x active), double, one query per row.
  RowMatrixXd Embed(const Eigen::MatrixXd& Q) const;

  /// Embed(clip((X - 1 mean^T) diag(1/sd), -clip, clip)) in one pass over X, bit for bit what
  /// Embed(Standardizer::TransformClipped(X)) returns for that standardizer's mean and sd (the
  /// same operations per entry); only the active columns of X are read.
  /// @param all_finite if not null: set to whether every entry of X's active columns is finite
  ///        (the embedding of a non-finite entry is meaningless).
  /// @pre mean.size() == sd.size() == dimension(), X.cols() == dimension().
  RowMatrixXd EmbedStandardizedClipped(const Eigen::MatrixXd& X, const Eigen::VectorXd& mean,
                                       const Eigen::VectorXd& sd, double clip, bool* all_finite = nullptr) const;

  /// An upper bound on |z_c| over every embedding EmbedStandardizedClipped(., ., ., clip) can
  /// return: max_c sqrt(m_c) clip (the rounded product bounds every rounded sqrt(m_c) z).
  double MaxEmbeddedMagnitude(double clip) const;

  int size() const { return static_cast<int>(Zd_.rows()); }
  int dimension() const { return static_cast<int>(metric_diagonal_.size()); }
  const std::vector<int>& active_dimensions() const { return active_; }
  const Eigen::VectorXd& metric_diagonal() const { return metric_diagonal_; }
  /// Reference rows embedded: size() x active_dimensions().size().
  const RowMatrixXd& embedded_references() const { return Zd_; }
  DistanceKernel kernel() const { return packed_.kernel(); }

 private:
  Eigen::VectorXd metric_diagonal_;
  std::vector<int> active_;   // dimensions with m_d > 0
  Eigen::VectorXd sqrt_m_;    // sqrt(m_d) over active dims
  RowMatrixXd Zd_;            // references embedded, double, row-major
  double max_ref_norm2_ = 0.0;  // max_x |z_x|^2
  PackedReferences packed_;   // same, float, packed for the distance kernel
};

}  // namespace graspd::models
