#pragma once
// Dense pairwise squared Euclidean distances through one matrix product, and k-smallest
// selection per row. Shared by LMNN, the k-NN filter and the KDE ranker.
//
// Rows are samples. For A (m x D) and B (n x D):
//   D2(i, j) = |a_i|^2 + |b_j|^2 - 2 a_i . b_j
// computed as row norms plus one GEMM (A * B^T). Cancellation can make an entry slightly
// negative; entries are clamped at 0.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace graspd::models {

/// D2 (m x n) with D2(i, j) = |A.row(i) - B.row(j)|^2, clamped at 0. Scalar: float or double.
template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> PairwiseSquaredDistances(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& A,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& B) {
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  const Vector a2 = A.rowwise().squaredNorm();
  const Vector b2 = B.rowwise().squaredNorm();
  Matrix D2(A.rows(), B.rows());
  // D2 = -2 A B^T + a2 1^T + 1 b2^T
  D2.noalias() = Scalar(-2) * A * B.transpose();
  D2.colwise() += a2;
  D2.rowwise() += b2.transpose();
  return D2.cwiseMax(Scalar(0));
}

/// One neighbour: column index into the reference set and its squared distance.
struct Neighbour {
  int index = -1;
  double squared_distance = 0.0;
};

/// The `k` smallest entries of `row` (length n), ascending by (distance, index) so ties break
/// deterministically toward the lower index. Returns min(k, n) neighbours.
template <typename RowExpr>
std::vector<Neighbour> SmallestK(const RowExpr& row, int k) {
  std::vector<Neighbour> best;
  const int n = static_cast<int>(row.size());
  const int kk = k < n ? k : n;
  if (kk <= 0) return best;
  best.reserve(kk + 1);
  // Insertion into a sorted list of size kk: O(n) compares for the usual case where a new
  // entry is not among the best (one compare against the current worst).
  for (int j = 0; j < n; ++j) {
    const double d = static_cast<double>(row[j]);
    if (static_cast<int>(best.size()) == kk && !(d < best.back().squared_distance)) continue;
    Neighbour nb{j, d};
    auto it = best.end();
    while (it != best.begin() && (it - 1)->squared_distance > d) --it;
    best.insert(it, nb);
    if (static_cast<int>(best.size()) > kk) best.pop_back();
  }
  return best;
}

}  // namespace graspd::models
