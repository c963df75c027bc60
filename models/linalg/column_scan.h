#pragma once
// Vectorized passes over one column of float distances, for the exact k-nearest selection
// of MetricNeighbourIndex (AVX-512 when the CPU has it, else portable code the compiler
// vectorizes for baseline x86-64).

#include <vector>

namespace graspd::models {

/// Lanes of LaneMinima.
constexpr int kScanLanes = 64;

/// lane_all[l] = min over i = l (mod kScanLanes) of col[i] (+inf for an empty lane); when
/// penalty != nullptr also lane_subset[l], the same over col[i] + penalty[i] (penalty 0 or
/// +inf per entry). When block_min != nullptr also, for each whole block b < n / kScanLanes of
/// kScanLanes entries, kBlockMinima values block_min[kBlockMinima b + t] = min over j of
/// col[kScanLanes b + kBlockMinima j + t] (for IndicesAtMost to skip the block).
/// @param avx512 use the AVX-512 version when the CPU supports it.
void LaneMinima(const float* col, const float* penalty, int n, float* lane_all, float* lane_subset,
                bool avx512 = true, float* block_min = nullptr);

/// Minima per block of LaneMinima (one vector of 16 floats).
constexpr int kBlockMinima = 16;

/// The k-th smallest of the kScanLanes values lane[] (with multiplicity; +inf when k > kScanLanes),
/// e.g. T' of MetricNeighbourIndex from LaneMinima's output. @pre k >= 1, no NaN.
float KthSmallestLane(const float* lane, int k, bool avx512 = true);

/// Writes to out[0 .. count) every i in [0, n) with col[i] <= bound, ascending, and returns
/// count; out has room for n. block_min (optional): LaneMinima's block minima of col; a block
/// none of whose minima is <= bound is skipped.
int IndicesAtMost(const float* col, int n, float bound, int* out, bool avx512 = true,
                  const float* block_min = nullptr);

namespace column_scan_internal {
void LaneMinimaAvx512(const float* col, const float* penalty, int n, float* lane_all, float* lane_subset,
                      float* block_min);
float KthSmallestLaneAvx512(const float* lane, int k);
int IndicesAtMostAvx512(const float* col, int n, float bound, int* out, const float* block_min);
}  // namespace column_scan_internal

}  // namespace graspd::models
