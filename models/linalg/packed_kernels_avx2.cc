// AVX2 + FMA micro-kernel of PackedReferences: 16 references x 6 queries of accumulators.
#include <algorithm>
#include <cstddef>

#include "models/linalg/packed_kernels.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

namespace graspd::models::packed_internal {
namespace {

constexpr int W = kAvx2RefWidth;
constexpr int QW = kAvx2QueryWidth;
constexpr int kRefChunk = 8;  // panels kept hot while every query panel passes over them

// d2(i, r) = max(0, x2_i + q2_r - 2 sum_d x_id q_rd) into out (see KernelArgs).
__attribute__((target("avx2,fma"))) void Run(const KernelArgs& k) {
  const int num_qp = (k.m + QW - 1) / QW;
  alignas(32) float tmp[W];
  // Accumulators leave registers only here, after the d loop (a variable index into lo / hi
  // would make the compiler keep them in memory inside the loop).
  alignas(32) float acc[QW][W];
  const __m256 minus2 = _mm256_set1_ps(-2.0f);
  const __m256 zero = _mm256_setzero_ps();
  for (int c0 = 0; c0 < k.num_panels; c0 += kRefChunk) {
    const int c1 = std::min(k.num_panels, c0 + kRefChunk);
    for (int qp = 0; qp < num_qp; ++qp) {
      const float* Q = k.qpack + static_cast<std::size_t>(qp) * k.a * QW;
      const int r0 = qp * QW;
      const int rn = std::min(QW, k.m - r0);
      for (int p = c0; p < c1; ++p) {
        const float* P = k.panels + static_cast<std::size_t>(p) * k.a * W;
        __m256 lo[QW], hi[QW];
        for (int j = 0; j < QW; ++j) lo[j] = hi[j] = _mm256_setzero_ps();
        // acc_tj += x_{16p + t, d} q_{r0 + j, d}
        for (int d = 0; d < k.a; ++d) {
          const __m256 v0 = _mm256_loadu_ps(P + d * W);
          const __m256 v1 = _mm256_loadu_ps(P + d * W + 8);
          const float* qd = Q + d * QW;
          for (int j = 0; j < QW; ++j) {
            const __m256 b = _mm256_broadcast_ss(qd + j);
            lo[j] = _mm256_fmadd_ps(v0, b, lo[j]);
            hi[j] = _mm256_fmadd_ps(v1, b, hi[j]);
          }
        }
        for (int j = 0; j < QW; ++j) {
          _mm256_store_ps(acc[j], lo[j]);
          _mm256_store_ps(acc[j] + 8, hi[j]);
        }
        const int i0 = p * W;
        const int in = std::min(W, k.n - i0);
        const __m256 x2lo = _mm256_loadu_ps(k.x2 + i0), x2hi = _mm256_loadu_ps(k.x2 + i0 + 8);
        for (int j = 0; j < rn; ++j) {
          const __m256 q2j = _mm256_set1_ps(k.q2[r0 + j]);
          // d2 = max(0, x2 + q2 - 2 acc)
          const __m256 dlo =
              _mm256_max_ps(zero, _mm256_fmadd_ps(minus2, _mm256_load_ps(acc[j]), _mm256_add_ps(x2lo, q2j)));
          const __m256 dhi =
              _mm256_max_ps(zero, _mm256_fmadd_ps(minus2, _mm256_load_ps(acc[j] + 8), _mm256_add_ps(x2hi, q2j)));
          float* col = k.out + static_cast<std::size_t>(r0 + j) * k.n + i0;
          if (in == W) {
            _mm256_storeu_ps(col, dlo);
            _mm256_storeu_ps(col + 8, dhi);
          } else {
            _mm256_store_ps(tmp, dlo);
            _mm256_store_ps(tmp + 8, dhi);
            std::copy(tmp, tmp + in, col);
          }
        }
      }
    }
  }
}

}  // namespace

void KernelAvx2(const KernelArgs& args) { Run(args); }

}  // namespace graspd::models::packed_internal

#else
namespace graspd::models::packed_internal {
void KernelAvx2(const KernelArgs&) {}  // never selected: CpuSupportsAvx2() is false
}  // namespace graspd::models::packed_internal
#endif
