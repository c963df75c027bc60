#include "models/linalg/packed_distances.h"

#include <random>

#include <gtest/gtest.h>

namespace graspd::models {
namespace {

// Every evaluation path the CPU has (AMX, AVX-512, AVX2, Eigen GEMM) against double brute
// force, within the path's own documented bound, on sizes that leave partial reference
// panels (16, 48) and query panels (6, 8, 16) and dimensions that are not a multiple of 32.
TEST(PackedReferencesTest, EveryPathMatchesBruteForceWithinItsBoundOnRaggedSizes) {
  std::mt19937_64 rng(3);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (const auto& [n, a, m] : std::vector<std::tuple<int, int, int>>{{37, 13, 11}, {16, 1, 6}, {5, 104, 257}, {1, 3, 1}, {50, 33, 17}, {2000, 104, 40}}) {
    Eigen::MatrixXf X(n, a), Q(m, a);
    for (int i = 0; i < X.size(); ++i) X.data()[i] = normal(rng);
    for (int i = 0; i < Q.size(); ++i) Q.data()[i] = normal(rng);
    for (DistanceKernel kernel : {DistanceKernel::kAmx, DistanceKernel::kAvx512, DistanceKernel::kAvx2, DistanceKernel::kPortable}) {
      const PackedReferences refs(X, kernel);
      const int simd = static_cast<int>(refs.kernel());
      Eigen::MatrixXf D2t;
      refs.SquaredDistances(Q, &D2t);
      ASSERT_EQ(D2t.rows(), n);
      ASSERT_EQ(D2t.cols(), m);
      // The bfloat16 split keeps the first pass selective: c <= 2.5e-4 up to 128 dimensions
      // (about 8 times the float bound at a = 104; one bfloat16 alone would be ~1.6e-2).
      EXPECT_LT(refs.ErrorBoundFactor(), 2.5e-4) << "simd " << simd;
      for (int i = 0; i < n; ++i) {
        for (int r = 0; r < m; ++r) {
          const double exact = (X.row(i).cast<double>() - Q.row(r).cast<double>()).squaredNorm();
          const double bound = refs.ErrorBoundFactor() * (X.row(i).cast<double>().squaredNorm() +
                                                          Q.row(r).cast<double>().squaredNorm()) +
                               refs.AbsoluteErrorBound();
          EXPECT_NEAR(D2t(i, r), exact, bound) << n << " " << a << " " << m << " simd " << simd;
          EXPECT_NEAR(D2t(i, r), exact, 1e-4 * (1.0 + exact)) << n << " " << a << " " << m << " simd " << simd;
        }
      }
    }
  }
  // A query equal to a reference: distance clamped at exactly >= 0 (every path).
  for (DistanceKernel kernel : {DistanceKernel::kAmx, DistanceKernel::kAvx512, DistanceKernel::kAvx2, DistanceKernel::kPortable}) {
    Eigen::MatrixXf X = Eigen::MatrixXf::Constant(3, 4, 1e3f);
    Eigen::MatrixXf D2t;
    PackedReferences(X, kernel).SquaredDistances(X.topRows(1), &D2t);
    EXPECT_GE(D2t.minCoeff(), 0.0f);
  }
}

// The AMX path is chosen by default where the CPU and OS allow it, and otherwise falls back;
// either way kernel() names the path that runs.
TEST(PackedReferencesTest, AutoPicksTheFastestAvailablePath) {
  const Eigen::MatrixXf X = Eigen::MatrixXf::Ones(20, 8);
  const PackedReferences refs(X);
  if (PackedReferences::CpuSupportsAmx()) {
    EXPECT_EQ(refs.kernel(), DistanceKernel::kAmx);
    EXPECT_GT(refs.AbsoluteErrorBound(), 0.0);
  } else if (PackedReferences::CpuSupportsAvx512()) {
    EXPECT_EQ(refs.kernel(), DistanceKernel::kAvx512);
  } else {
    EXPECT_NE(refs.kernel(), DistanceKernel::kAmx);
  }
  EXPECT_EQ(PackedReferences(X, DistanceKernel::kPortable).AbsoluteErrorBound(), 0.0);
}

}  // namespace
}  // namespace graspd::models
