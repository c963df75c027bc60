// AVX-512F versions of the column passes (column_scan.h): 64 lanes = four vector registers.
#include <algorithm>
#include <limits>

#include "models/linalg/column_scan.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

namespace graspd::models::column_scan_internal {

__attribute__((target("avx512f"))) void LaneMinimaAvx512(const float* col, const float* penalty, int n,
                                                         float* lane_all, float* lane_subset, float* block_min) {
  static_assert(kBlockMinima == 16, "one register per block");
  static_assert(kScanLanes == 64, "four 16-float registers");
  const __m512 inf = _mm512_set1_ps(std::numeric_limits<float>::infinity());
  __m512 a0 = inf, a1 = inf, a2 = inf, a3 = inf, s0 = inf, s1 = inf, s2 = inf, s3 = inf;
  int i = 0;
  for (; i + 64 <= n; i += 64) {
    const __m512 c0 = _mm512_loadu_ps(col + i), c1 = _mm512_loadu_ps(col + i + 16);
    const __m512 c2 = _mm512_loadu_ps(col + i + 32), c3 = _mm512_loadu_ps(col + i + 48);
    a0 = _mm512_min_ps(a0, c0);
    a1 = _mm512_min_ps(a1, c1);
    a2 = _mm512_min_ps(a2, c2);
    a3 = _mm512_min_ps(a3, c3);
    if (block_min != nullptr) {
      _mm512_storeu_ps(block_min + i / 64 * 16, _mm512_min_ps(_mm512_min_ps(c0, c1), _mm512_min_ps(c2, c3)));
    }
    if (penalty != nullptr) {
      s0 = _mm512_min_ps(s0, _mm512_add_ps(c0, _mm512_loadu_ps(penalty + i)));
      s1 = _mm512_min_ps(s1, _mm512_add_ps(c1, _mm512_loadu_ps(penalty + i + 16)));
      s2 = _mm512_min_ps(s2, _mm512_add_ps(c2, _mm512_loadu_ps(penalty + i + 32)));
      s3 = _mm512_min_ps(s3, _mm512_add_ps(c3, _mm512_loadu_ps(penalty + i + 48)));
    }
  }
  _mm512_storeu_ps(lane_all, a0);
  _mm512_storeu_ps(lane_all + 16, a1);
  _mm512_storeu_ps(lane_all + 32, a2);
  _mm512_storeu_ps(lane_all + 48, a3);
  if (penalty != nullptr) {
    _mm512_storeu_ps(lane_subset, s0);
    _mm512_storeu_ps(lane_subset + 16, s1);
    _mm512_storeu_ps(lane_subset + 32, s2);
    _mm512_storeu_ps(lane_subset + 48, s3);
  }
  for (int l = 0; i < n; ++i, ++l) {
    lane_all[l] = std::min(lane_all[l], col[i]);
    if (penalty != nullptr) lane_subset[l] = std::min(lane_subset[l], col[i] + penalty[i]);
  }
}

// Repeatedly: s = the smallest remaining value, c = how many lanes hold it; when the c
// copies reach rank k, s is the answer, else they are replaced by +inf. Branch-free inside an
// iteration (the scalar insertion mispredicts on most of its inserts); about k iterations.
__attribute__((target("avx512f,popcnt"))) float KthSmallestLaneAvx512(const float* lane, int k) {
  const __m512 inf = _mm512_set1_ps(std::numeric_limits<float>::infinity());
  __m512 v0 = _mm512_loadu_ps(lane), v1 = _mm512_loadu_ps(lane + 16);
  __m512 v2 = _mm512_loadu_ps(lane + 32), v3 = _mm512_loadu_ps(lane + 48);
  int remaining = k;
  for (;;) {
    const float s = _mm512_reduce_min_ps(_mm512_min_ps(_mm512_min_ps(v0, v1), _mm512_min_ps(v2, v3)));
    const __m512 sv = _mm512_set1_ps(s);
    const __mmask16 e0 = _mm512_cmp_ps_mask(v0, sv, _CMP_EQ_OQ), e1 = _mm512_cmp_ps_mask(v1, sv, _CMP_EQ_OQ);
    const __mmask16 e2 = _mm512_cmp_ps_mask(v2, sv, _CMP_EQ_OQ), e3 = _mm512_cmp_ps_mask(v3, sv, _CMP_EQ_OQ);
    remaining -= __builtin_popcount((static_cast<unsigned>(e0) << 16 | e1)) +
                 __builtin_popcount((static_cast<unsigned>(e2) << 16 | e3));
    // s = +inf: every lane holds it, so remaining <= 0 here (k <= kScanLanes).
    if (remaining <= 0) return s;
    v0 = _mm512_mask_mov_ps(v0, e0, inf);
    v1 = _mm512_mask_mov_ps(v1, e1, inf);
    v2 = _mm512_mask_mov_ps(v2, e2, inf);
    v3 = _mm512_mask_mov_ps(v3, e3, inf);
  }
}

// The hits among col[j1 .. j1 + 16) to out[count ..] with one compress store (no branch per
// hit); returns the new count.
__attribute__((target("avx512f,popcnt"))) inline int ChunkAtMost(const float* col, int j1, __m512 b, int* out,
                                                                 int count) {
  const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __mmask16 mask = _mm512_cmp_ps_mask(_mm512_loadu_ps(col + j1), b, _CMP_LE_OQ);
  _mm512_mask_compressstoreu_epi32(out + count, mask, _mm512_add_epi32(iota, _mm512_set1_epi32(j1)));
  return count + __builtin_popcount(mask);
}

__attribute__((target("avx512f,popcnt"))) int IndicesAtMostAvx512(const float* col, int n, float bound, int* out,
                                                                  const float* block_min) {
  const __m512 b = _mm512_set1_ps(bound);
  int count = 0;
  int j0 = 0;
  // Whole blocks of 64: one compare of the block's 16 minima skips a block without a hit.
  if (block_min != nullptr) {
    const int blocks = n / 64;
    for (int blk = 0; blk < blocks; ++blk) {
      if (_mm512_cmp_ps_mask(_mm512_loadu_ps(block_min + 16 * blk), b, _CMP_LE_OQ) == 0) continue;
      for (int j1 = 64 * blk; j1 < 64 * blk + 64; j1 += 16) count = ChunkAtMost(col, j1, b, out, count);
    }
    j0 = 64 * blocks;
  }
  for (; j0 + 16 <= n; j0 += 16) {
    if (_mm512_cmp_ps_mask(_mm512_loadu_ps(col + j0), b, _CMP_LE_OQ) != 0) count = ChunkAtMost(col, j0, b, out, count);
  }
  for (int j = j0; j < n; ++j) {
    if (col[j] <= bound) out[count++] = j;
  }
  return count;
}

}  // namespace graspd::models::column_scan_internal

#else
namespace graspd::models::column_scan_internal {
// Never selected: PackedReferences::CpuSupportsAvx512() is false.
void LaneMinimaAvx512(const float*, const float*, int, float*, float*, float*) {}
float KthSmallestLaneAvx512(const float*, int) { return 0.0f; }
int IndicesAtMostAvx512(const float*, int, float, int*, const float*) { return 0; }
}  // namespace graspd::models::column_scan_internal
#endif
