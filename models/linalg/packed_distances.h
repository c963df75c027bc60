#pragma once
// Squared Euclidean distances between a fixed reference set and blocks of queries, in single
// precision, for the k-NN filter and KDE neighbour searches (MetricNeighbourIndex):
//   D2t(i, r) = |x_i|^2 + |q_r|^2 - 2 x_i . q_r          (references x rows, queries columns)
// The reference rows are packed once into panels of 16 rows (panel p holds rows 16p..16p+15,
// dimension-major: panel[d * 16 + t] = x_{16p + t, d}, zero padded), so the inner product
// runs over contiguous memory.
// Two evaluations of the same algebra:
//   - an AVX2 + FMA micro-kernel (16 references x 6 queries of accumulators), compiled with a
//     function target attribute and chosen at run time only when the CPU supports both (no
//     -march flag: the rest of the library, and Eigen's templates, stay baseline x86-64);
//   - otherwise Eigen's GEMM on the unpacked matrix.
// Results agree to float rounding (~1e-6 relative of |x|^2 + |q|^2); callers that need exact
// values recompute them in double for the selected neighbours.
//
// Copyable value type.

#include <vector>

#include <Eigen/Core>

namespace graspd::models {

class PackedReferences {
 public:
  PackedReferences() = default;
  /// @param allow_simd false forces the Eigen path (tests compare the two).
  explicit PackedReferences(const Eigen::MatrixXf& X, bool allow_simd = true);

  /// D2t (size() x Q.rows()) for the queries Q (m x dimension()), clamped at 0.
  void SquaredDistances(const Eigen::MatrixXf& Q, Eigen::MatrixXf* D2t) const;

  int size() const { return static_cast<int>(X_.rows()); }
  int dimension() const { return static_cast<int>(X_.cols()); }
  /// True when this machine supports the AVX2 + FMA kernel.
  static bool CpuSupportsAvx2();
  /// True when SquaredDistances uses it (CPU support, allow_simd, dimension() > 0).
  bool uses_simd() const { return !panels_.empty(); }

 private:
  Eigen::MatrixXf X_;         // unpacked (fallback path)
  Eigen::VectorXf x2_;        // |x_i|^2
  std::vector<float> panels_; // ceil(n / 16) panels of dimension() x 16
};

}  // namespace graspd::models
