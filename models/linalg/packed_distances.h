#pragma once
// Squared Euclidean distances between a fixed reference set and batches of queries, in single
// precision, for the k-NN filter and KDE neighbour searches (MetricNeighbourIndex):
//   d2(i, r) = |x_i|^2 + |q_r|^2 - 2 x_i . q_r          (reference i, query r), clamped at 0
// The reference rows are packed once into panels of W rows (panel p holds rows W p .. W p + W-1,
// dimension-major: panel[d * W + t] = x_{W p + t, d}, zero padded), so the inner product runs
// over contiguous memory.
// Four evaluations of the same algebra, chosen at construction (kAuto: the fastest the CPU
// and OS run):
//   - kAmx:    inner products on the AMX tile unit in bfloat16 inputs with float accumulation,
//              16 x 16 blocks (AMX-TILE + AMX-BF16, and Linux's grant of the tile state);
//   - kAvx512: 48 references x 8 queries of accumulators (AVX-512F);
//   - kAvx2:   16 references x 6 queries (AVX2 + FMA);
//   - kPortable: Eigen's GEMM on the unpacked matrix, in blocks of queries.
// The SIMD kernels are compiled with function target attributes and run only when the CPU
// supports them (no -march flag: the rest of the library, and Eigen's templates, stay
// baseline x86-64).
//
// Rounding (float paths): with a = dimension(), u = 2^-24 and x, q the float inputs,
//   |d2_float - |x - q|^2| <= (2 gamma_a + 5 u) (|x|^2 + |q|^2),   gamma_a = a u / (1 - a u)
// (Higham, Accuracy and Stability of Numerical Algorithms, §3.1: each dot product and squared
// norm errs by <= gamma_a times the sum of |terms|; the sums x2 + q2 - 2 acc add a few u).
// The AMX path splits each float into two bfloat16 (x = x_hi + x_lo to 2^-16 |x|) for the
// inner product only (norms stay float): x.q ~ x_hi.q_hi + x_hi.q_lo + x_lo.q_hi, three tile
// products. Products of bf16 values are exact in float, so the inner product errs by
//   3.1 * 2^-16 sum |x_d q_d| + gamma_{3 kpad} sum |terms|,   sum |x_d q_d| <= (|x|^2 + |q|^2) / 2
// (gamma with 2 u per addition, kpad = a rounded up to 32): about 6 times the float bound.
// The tile unit flushes subnormal inputs and results to zero (absolute error, below 2^-100 for
// any dimension up to 2^20): AbsoluteErrorBound().
// ErrorBoundFactor() returns a safe constant c for |error| <= c (|x|^2 + |q|^2) + AbsoluteErrorBound()
// that also covers rounding the double inputs to float (see MetricNeighbourIndex).
//
// Copyable value type.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace graspd::models {

enum class DistanceKernel { kAuto, kAvx512, kAvx2, kPortable, kAmx };

class PackedReferences {
 public:
  PackedReferences() = default;
  /// @param kernel requested evaluation; one the CPU lacks falls back to the next narrower
  ///        (kAmx -> kAvx512 -> kAvx2 -> kPortable). kernel() tells which one runs.
  explicit PackedReferences(const Eigen::MatrixXf& X, DistanceKernel kernel = DistanceKernel::kAuto);

  /// D2t (size() x Q.rows()) for the queries Q (m x dimension()), clamped at 0.
  void SquaredDistances(const Eigen::MatrixXf& Q, Eigen::MatrixXf* D2t) const;

  int size() const { return static_cast<int>(X_.rows()); }
  int dimension() const { return static_cast<int>(X_.cols()); }
  DistanceKernel kernel() const { return kernel_; }
  /// c with |d2_float - |x - q|^2| <= c (|x|^2 + |q|^2) for a = dimension(), including the
  /// rounding of double inputs to float (margin factor 2 over the analysis above).
  double ErrorBoundFactor() const;
  /// Absolute part of the error bound (subnormal flushing on the AMX path; 0 elsewhere).
  double AbsoluteErrorBound() const;

  static bool CpuSupportsAvx2();
  static bool CpuSupportsAvx512();
  /// AMX-TILE + AMX-BF16 + AVX-512F, and the OS granted this process the tile state.
  static bool CpuSupportsAmx();

 private:
  int panel_width() const;
  int query_panel_width() const;

  DistanceKernel kernel_ = DistanceKernel::kPortable;
  Eigen::MatrixXf X_;         // unpacked (portable path)
  Eigen::VectorXf x2_;        // |x_i|^2, padded to whole panels with 0
  std::vector<float> panels_; // ceil(n / W) panels of dimension() x W
  std::vector<std::uint16_t> bf16_hi_, bf16_lo_;  // AMX: ceil(n / 16) groups (packed_kernels.h)
  int kpad_ = 0;                            // AMX: dimension() rounded up to 32
};

}  // namespace graspd::models
