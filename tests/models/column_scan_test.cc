#include "models/linalg/column_scan.h"

#include <algorithm>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "models/linalg/packed_distances.h"

namespace graspd::models {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The k-th smallest by sorting (with multiplicity; +inf beyond the values).
float SortedKth(std::vector<float> v, int k) {
  std::sort(v.begin(), v.end());
  return k <= static_cast<int>(v.size()) ? v[static_cast<std::size_t>(k - 1)] : kInf;
}

TEST(ColumnScanTest, KthSmallestLaneMatchesSortingOnBothPathsWithDuplicatesAndInfinities) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> small(0, 6);  // few distinct values: many duplicates
  std::uniform_real_distribution<float> value(0.0f, 10.0f);
  std::bernoulli_distribution infinite(0.3);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<float> lane(kScanLanes);
    for (float& x : lane) {
      x = trial % 3 == 0 ? static_cast<float>(small(rng)) : value(rng);
      if (trial % 2 == 1 && infinite(rng)) x = kInf;
    }
    if (trial == 7) std::fill(lane.begin(), lane.end(), kInf);
    if (trial == 8) std::fill(lane.begin(), lane.end(), 2.5f);
    for (int k = 1; k <= kScanLanes + 1; ++k) {
      const float want = SortedKth(lane, k);
      EXPECT_EQ(KthSmallestLane(lane.data(), k, /*avx512=*/false), want) << "trial " << trial << " k " << k;
      EXPECT_EQ(KthSmallestLane(lane.data(), k, /*avx512=*/true), want)
          << "trial " << trial << " k " << k << " (AVX-512: " << PackedReferences::CpuSupportsAvx512() << ")";
    }
  }
}

TEST(ColumnScanTest, LaneMinimaAndIndicesAtMostWithBlockMinimaMatchNaiveScans) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> value(0.0f, 100.0f);
  for (int n : {0, 5, 63, 64, 65, 200, 2000, 2001}) {
    std::vector<float> col(static_cast<std::size_t>(n)), penalty(static_cast<std::size_t>(n) + 1);  // never null
    for (int i = 0; i < n; ++i) {
      col[i] = value(rng);
      penalty[i] = i % 3 == 0 ? 0.0f : kInf;
    }
    for (bool avx512 : {false, true}) {
      const std::string what = "n " + std::to_string(n) + " avx512 " + std::to_string(avx512);
      float lane_all[kScanLanes], lane_subset[kScanLanes];
      std::vector<float> block_min(static_cast<std::size_t>(n / kScanLanes * kBlockMinima) + 1, -1.0f);
      LaneMinima(col.data(), penalty.data(), n, lane_all, lane_subset, avx512, block_min.data());
      for (int l = 0; l < kScanLanes; ++l) {
        float want_all = kInf, want_subset = kInf;
        for (int i = l; i < n; i += kScanLanes) {
          want_all = std::min(want_all, col[i]);
          want_subset = std::min(want_subset, col[i] + penalty[i]);
        }
        EXPECT_EQ(lane_all[l], want_all) << what << " lane " << l;
        EXPECT_EQ(lane_subset[l], want_subset) << what << " lane " << l;
      }
      for (int b = 0; b < n / kScanLanes; ++b) {
        for (int t = 0; t < kBlockMinima; ++t) {
          float want = kInf;
          for (int i = kScanLanes * b + t; i < kScanLanes * (b + 1); i += kBlockMinima) want = std::min(want, col[i]);
          EXPECT_EQ(block_min[static_cast<std::size_t>(b * kBlockMinima + t)], want) << what << " block " << b;
        }
      }
      for (float bound : {-1.0f, 0.5f, 3.0f, 50.0f, kInf}) {
        std::vector<int> want, plain(static_cast<std::size_t>(n), -1), blocked(plain);
        for (int i = 0; i < n; ++i) {
          if (col[i] <= bound) want.push_back(i);
        }
        plain.resize(static_cast<std::size_t>(IndicesAtMost(col.data(), n, bound, plain.data(), avx512)));
        blocked.resize(
            static_cast<std::size_t>(IndicesAtMost(col.data(), n, bound, blocked.data(), avx512, block_min.data())));
        EXPECT_EQ(plain, want) << what << " bound " << bound;
        EXPECT_EQ(blocked, want) << what << " bound " << bound;
      }
    }
  }
}

}  // namespace
}  // namespace graspd::models
