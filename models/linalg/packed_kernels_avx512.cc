// AVX-512F micro-kernel of PackedReferences: 48 references (three 16-float vectors) x 8
// queries of accumulators (24 of the 32 vector registers). Query panels are the outer loop:
// the 8 queries stay in L1 while the reference panels stream from L2.
#include <algorithm>
#include <cstddef>

#include "models/linalg/packed_kernels.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

namespace graspd::models::packed_internal {
namespace {

constexpr int W = kAvx512RefWidth;
constexpr int QW = kAvx512QueryWidth;
constexpr int V = W / 16;  // vectors per panel row

__attribute__((target("avx512f"))) void Run(const KernelArgs& k) {
  const int num_qp = (k.m + QW - 1) / QW;
  alignas(64) float acc[QW][W];
  const __m512 minus2 = _mm512_set1_ps(-2.0f);
  const __m512 zero = _mm512_setzero_ps();
  for (int qp = 0; qp < num_qp; ++qp) {
    const float* Q = k.qpack + static_cast<std::size_t>(qp) * k.a * QW;
    const int r0 = qp * QW;
    const int rn = std::min(QW, k.m - r0);
    for (int p = 0; p < k.num_panels; ++p) {
      const float* P = k.panels + static_cast<std::size_t>(p) * k.a * W;
      __m512 c[QW][V];
#pragma GCC unroll 8
      for (int j = 0; j < QW; ++j) {
#pragma GCC unroll 3
        for (int v = 0; v < V; ++v) c[j][v] = _mm512_setzero_ps();
      }
      // c_tj += x_{48p + t, d} q_{r0 + j, d}
      for (int d = 0; d < k.a; ++d) {
        __m512 x[V];
#pragma GCC unroll 3
        for (int v = 0; v < V; ++v) x[v] = _mm512_loadu_ps(P + d * W + 16 * v);
        const float* qd = Q + d * QW;
#pragma GCC unroll 8
        for (int j = 0; j < QW; ++j) {
          const __m512 b = _mm512_set1_ps(qd[j]);
#pragma GCC unroll 3
          for (int v = 0; v < V; ++v) c[j][v] = _mm512_fmadd_ps(x[v], b, c[j][v]);
        }
      }
#pragma GCC unroll 8
      for (int j = 0; j < QW; ++j) {
#pragma GCC unroll 3
        for (int v = 0; v < V; ++v) _mm512_store_ps(acc[j] + 16 * v, c[j][v]);
      }
      const int i0 = p * W;
      const int in = std::min(W, k.n - i0);
      for (int v = 0; v < V; ++v) {
        const int lanes = std::min(16, in - 16 * v);
        if (lanes <= 0) break;
        const __mmask16 valid = lanes >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << lanes) - 1u);
        const __m512 x2 = _mm512_loadu_ps(k.x2 + i0 + 16 * v);
        for (int j = 0; j < rn; ++j) {
          // d2 = max(0, x2 + q2 - 2 acc)
          const __m512 s = _mm512_add_ps(x2, _mm512_set1_ps(k.q2[r0 + j]));
          const __m512 d2 = _mm512_max_ps(zero, _mm512_fmadd_ps(minus2, _mm512_load_ps(acc[j] + 16 * v), s));
          _mm512_mask_storeu_ps(k.out + static_cast<std::size_t>(r0 + j) * k.n + i0 + 16 * v, valid, d2);
        }
      }
    }
  }
}

}  // namespace

void KernelAvx512(const KernelArgs& args) { Run(args); }

}  // namespace graspd::models::packed_internal

#else
namespace graspd::models::packed_internal {
void KernelAvx512(const KernelArgs&) {}  // never selected: CpuSupportsAvx512() is false
}  // namespace graspd::models::packed_internal
#endif
