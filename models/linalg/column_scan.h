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
/// +inf per entry). @param avx512 use the AVX-512 version when the CPU supports it.
void LaneMinima(const float* col, const float* penalty, int n, float* lane_all, float* lane_subset,
                bool avx512 = true);

/// Appends to *out every i in [0, n) with col[i] <= bound, ascending.
void IndicesAtMost(const float* col, int n, float bound, std::vector<int>* out, bool avx512 = true);

namespace column_scan_internal {
void LaneMinimaAvx512(const float* col, const float* penalty, int n, float* lane_all, float* lane_subset);
void IndicesAtMostAvx512(const float* col, int n, float bound, std::vector<int>* out);
}  // namespace column_scan_internal

}  // namespace graspd::models
