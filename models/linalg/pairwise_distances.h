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

/// |a - b|^2 over n doubles, summed in a fixed order (four interleaved partial sums, then
/// ((s0 + s1) + (s2 + s3)) + tail), so every caller gets bit-identical values for the same
/// inputs whatever their addresses. The exact distance of the neighbour searches.
inline double SquaredDistance(const double* a, const double* b, int n) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  int d = 0;
  for (; d + 4 <= n; d += 4) {
    const double e0 = a[d] - b[d], e1 = a[d + 1] - b[d + 1], e2 = a[d + 2] - b[d + 2], e3 = a[d + 3] - b[d + 3];
    s0 += e0 * e0;
    s1 += e1 * e1;
    s2 += e2 * e2;
    s3 += e3 * e3;
  }
  double s = (s0 + s1) + (s2 + s3);
  for (; d < n; ++d) s += (a[d] - b[d]) * (a[d] - b[d]);
  return s;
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
