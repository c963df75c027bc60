#include "models/linalg/packed_distances.h"

#include <random>

#include <gtest/gtest.h>

namespace graspd::models {
namespace {

// Both evaluation paths (AVX2 kernel when the CPU has it, Eigen GEMM) against double brute
// force, on sizes that leave partial reference panels (16) and query panels (6).
TEST(PackedReferencesTest, BothPathsMatchBruteForceOnRaggedSizes) {
  std::mt19937_64 rng(3);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (const auto& [n, a, m] : std::vector<std::tuple<int, int, int>>{{37, 13, 11}, {16, 1, 6}, {5, 104, 257}, {1, 3, 1}}) {
    Eigen::MatrixXf X(n, a), Q(m, a);
    for (int i = 0; i < X.size(); ++i) X.data()[i] = normal(rng);
    for (int i = 0; i < Q.size(); ++i) Q.data()[i] = normal(rng);
    for (DistanceKernel kernel : {DistanceKernel::kAvx512, DistanceKernel::kAvx2, DistanceKernel::kPortable}) {
      const PackedReferences refs(X, kernel);
      const int simd = static_cast<int>(refs.kernel());
      Eigen::MatrixXf D2t;
      refs.SquaredDistances(Q, &D2t);
      ASSERT_EQ(D2t.rows(), n);
      ASSERT_EQ(D2t.cols(), m);
      for (int i = 0; i < n; ++i) {
        for (int r = 0; r < m; ++r) {
          const double exact = (X.row(i).cast<double>() - Q.row(r).cast<double>()).squaredNorm();
          EXPECT_NEAR(D2t(i, r), exact, 1e-5 * (1.0 + exact)) << n << " " << a << " " << m << " simd " << simd;
        }
      }
    }
  }
  // A query equal to a reference: distance clamped at exactly >= 0.
  Eigen::MatrixXf X = Eigen::MatrixXf::Constant(3, 4, 1e3f);
  Eigen::MatrixXf D2t;
  PackedReferences(X).SquaredDistances(X.topRows(1), &D2t);
  EXPECT_GE(D2t.minCoeff(), 0.0f);
}

}  // namespace
}  // namespace graspd::models
