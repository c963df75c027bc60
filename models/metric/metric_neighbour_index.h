#pragma once
// Exact k-nearest-neighbour search in a learned diagonal metric (paper 002 Eq. 2):
//   D_M(q, x) = sum_d m_d (q_d - x_d)^2 = |z(q) - z(x)|^2,  z(x)_d = sqrt(m_d) x_d.
// Only the active dimensions (m_d > 0) are stored: a dimension LMNN drove to zero adds
// nothing to any distance, so dropping it is exact and saves work.
// Queries are batched: the squared distances of a block of queries to every reference row
// come from one matrix product (|z_q|^2 + |z_x|^2 - 2 z_q . z_x; PackedReferences, AVX2 when
// the CPU has it), evaluated in single precision (relative error ~1e-6 of |z|^2; it only affects the order of near-ties) — the
// values returned are recomputed exactly in double for the selected neighbours.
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

/// Neighbours of a batch of queries: row q holds the k nearest references, ascending.
struct NeighbourTable {
  Eigen::MatrixXi index;            ///< queries x k reference row indices
  Eigen::MatrixXd squared_distance; ///< queries x k values of D_M (double, exact)
  int k() const { return static_cast<int>(index.cols()); }
};

class MetricNeighbourIndex {
 public:
  MetricNeighbourIndex() = default;

  /// @param X reference rows (n x D), @param metric_diagonal m (D, all >= 0, finite).
  static absl::StatusOr<MetricNeighbourIndex> Create(const Eigen::MatrixXd& X,
                                                     const Eigen::VectorXd& metric_diagonal);

  /// The min(k, size()) nearest references of every row of Q (m x D). @pre Q.cols() == dimension().
  NeighbourTable Search(const Eigen::MatrixXd& Q, int k) const;

  /// One pass for two searches sharing the distance computation: the min(k, size()) nearest
  /// references into *all, and the min(k_subset, subset.size()) nearest among the rows
  /// `subset` into *in_subset (its indices are positions in `subset`). Same results as Search
  /// on the whole index and on an index of the subset rows. @pre subset entries in [0, size()).
  void SearchWithSubset(const Eigen::MatrixXd& Q, int k, const std::vector<int>& subset, int k_subset,
                        NeighbourTable* all, NeighbourTable* in_subset) const;

  /// z(Q) restricted to the active dimensions (m x active), double.
  Eigen::MatrixXd Embed(const Eigen::MatrixXd& Q) const;

  int size() const { return static_cast<int>(Zd_.rows()); }
  int dimension() const { return static_cast<int>(metric_diagonal_.size()); }
  const std::vector<int>& active_dimensions() const { return active_; }
  const Eigen::VectorXd& metric_diagonal() const { return metric_diagonal_; }
  /// Reference rows embedded: size() x active_dimensions().size().
  const RowMatrixXd& embedded_references() const { return Zd_; }

 private:
  // Fills row q of *table from candidate neighbours `nb` (indices via `to_reference`), with
  // exact double distances, sorted by (distance, index).
  template <typename ToReference>
  void FillExact(const Eigen::RowVectorXd& zq, const std::vector<Neighbour>& nb, ToReference to_reference,
                 int q, NeighbourTable* table) const;

  Eigen::VectorXd metric_diagonal_;
  std::vector<int> active_;   // dimensions with m_d > 0
  Eigen::VectorXd sqrt_m_;    // sqrt(m_d) over active dims
  RowMatrixXd Zd_;            // references embedded, double, row-major
  PackedReferences packed_;   // same, float, packed for the distance kernel
};

}  // namespace graspd::models
