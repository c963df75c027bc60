#include "models/linalg/column_scan.h"

#include <algorithm>
#include <limits>

#include "models/linalg/packed_distances.h"

namespace graspd::models {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Minimum of 16 floats as a pairwise tree (independent lanes, vectorizable), not a chain.
float Min16(const float* x) {
  float m8[8];
  for (int t = 0; t < 8; ++t) m8[t] = x[t] < x[t + 8] ? x[t] : x[t + 8];
  for (int t = 0; t < 4; ++t) m8[t] = m8[t] < m8[t + 4] ? m8[t] : m8[t + 4];
  return std::min(std::min(m8[0], m8[2]), std::min(m8[1], m8[3]));
}

}  // namespace

void LaneMinima(const float* col, const float* penalty, int n, float* lane_all, float* lane_subset, bool avx512,
                float* block_min) {
  if (avx512 && PackedReferences::CpuSupportsAvx512()) {
    column_scan_internal::LaneMinimaAvx512(col, penalty, n, lane_all, lane_subset, block_min);
    return;
  }
  constexpr int L = kScanLanes, B = kBlockMinima;
  std::fill(lane_all, lane_all + L, kInf);
  if (penalty != nullptr) std::fill(lane_subset, lane_subset + L, kInf);
  int i = 0;
  // Branch-free with fixed trip counts, so the compiler vectorizes the inner loops.
  for (; i + L <= n; i += L) {
    for (int l = 0; l < L; ++l) lane_all[l] = col[i + l] < lane_all[l] ? col[i + l] : lane_all[l];
    if (block_min != nullptr) {
      float* bm = block_min + i / L * B;
      for (int t = 0; t < B; ++t) bm[t] = col[i + t];
      for (int j = 1; j < L / B; ++j) {
        for (int t = 0; t < B; ++t) bm[t] = col[i + B * j + t] < bm[t] ? col[i + B * j + t] : bm[t];
      }
    }
    if (penalty == nullptr) continue;
    for (int l = 0; l < L; ++l) {
      const float v = col[i + l] + penalty[i + l];
      lane_subset[l] = v < lane_subset[l] ? v : lane_subset[l];
    }
  }
  for (int l = 0; i < n; ++i, ++l) {
    lane_all[l] = std::min(lane_all[l], col[i]);
    if (penalty != nullptr) lane_subset[l] = std::min(lane_subset[l], col[i] + penalty[i]);
  }
}

float KthSmallestLane(const float* lane, int k, bool avx512) {
  constexpr int L = kScanLanes;
  if (k > L) return kInf;
  if (avx512 && PackedReferences::CpuSupportsAvx512()) return column_scan_internal::KthSmallestLaneAvx512(lane, k);
  float best[L];  // the k smallest so far, ascending (insertion: few inserts after the first k)
  int size = 0;
  for (int l = 0; l < L; ++l) {
    const float v = lane[l];
    if (size == k && !(v < best[k - 1])) continue;
    int pos = size < k ? size++ : k - 1;
    while (pos > 0 && best[pos - 1] > v) {
      best[pos] = best[pos - 1];
      --pos;
    }
    best[pos] = v;
  }
  return best[k - 1];
}

int IndicesAtMost(const float* col, int n, float bound, int* out, bool avx512, const float* block_min) {
  if (avx512 && PackedReferences::CpuSupportsAvx512()) {
    return column_scan_internal::IndicesAtMostAvx512(col, n, bound, out, block_min);
  }
  int count = 0;
  int j0 = 0;
  // Whole blocks whose minima all exceed the bound (almost all of them) are skipped, then
  // chunks of 16 likewise.
  for (; block_min != nullptr && j0 + kScanLanes <= n; j0 += kScanLanes) {
    if (!(Min16(block_min + j0 / kScanLanes * kBlockMinima) <= bound)) continue;
    for (int j = j0; j < j0 + kScanLanes; ++j) {
      if (col[j] <= bound) out[count++] = j;
    }
  }
  for (; j0 + 16 <= n; j0 += 16) {
    if (!(Min16(col + j0) <= bound)) continue;
    for (int j = j0; j < j0 + 16; ++j) {
      if (col[j] <= bound) out[count++] = j;
    }
  }
  for (int j = j0; j < n; ++j) {
    if (col[j] <= bound) out[count++] = j;
  }
  return count;
}

}  // namespace graspd::models
