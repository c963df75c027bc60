// AVX-512F kernel of PackedGpMoments (packed_gp_moments.h, gp_moments_internal.h): one block of
// 24 candidates (three 8-double vectors), GPML Alg. 3.2 lines 4-6.
#include <cstddef>

#include "models/gp/gp_moments_internal.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

namespace graspd::models::gp_internal {
namespace {

constexpr int V = kCandidateBlock / 8;

// exp(x) = 2^n exp(r), n = round(x / ln2), r = x - n ln2 (Cody–Waite: ln2 = hi + lo with hi's
// low 21 bits zero, so n hi is exact for |n| < 2^21), |r| <= ln2 / 2; exp(r) by the Taylor
// polynomial of degree 13 in Horner form (remainder r^14 / 14! < 5e-18 at |r| = ln2 / 2);
// 2^n applied by VSCALEFPD. x < -708 gives 0 (the caller multiplies by sigma_f^2: an absolute
// error below 1e-307). Arguments here are <= 0 (x = -d2 / 2).
__attribute__((target("avx512f"))) inline __m512d Exp(__m512d x) {
  const __m512d kLog2e = _mm512_set1_pd(1.4426950408889634074);
  const __m512d kLn2Hi = _mm512_set1_pd(6.93147180369123816490e-01);
  const __m512d kLn2Lo = _mm512_set1_pd(1.90821492927058770002e-10);
  const __mmask8 tiny = _mm512_cmp_pd_mask(x, _mm512_set1_pd(-708.0), _CMP_LT_OQ);
  const __m512d n = _mm512_roundscale_pd(_mm512_mul_pd(x, kLog2e), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512d r = _mm512_fnmadd_pd(n, kLn2Hi, x);
  r = _mm512_fnmadd_pd(n, kLn2Lo, r);
  // 1 / k! for k = 13 .. 0.
  __m512d p = _mm512_set1_pd(1.0 / 6227020800.0);
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 479001600.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 39916800.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 3628800.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 362880.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 40320.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 5040.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 720.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 120.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 24.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0 / 6.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(0.5));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0));
  p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(1.0));
  const __m512d y = _mm512_scalef_pd(p, n);
  return _mm512_mask_blend_pd(tiny, y, _mm512_setzero_pd());
}

}  // namespace

__attribute__((target("avx512f"))) void ExpAvx512(const double* x, double* y, int count) {
  int i = 0;
  for (; i + 8 <= count; i += 8) _mm512_storeu_pd(y + i, Exp(_mm512_loadu_pd(x + i)));
  if (i < count) {
    const __mmask8 rest = static_cast<__mmask8>((1u << (count - i)) - 1u);
    _mm512_mask_storeu_pd(y + i, rest, Exp(_mm512_maskz_loadu_pd(rest, x + i)));
  }
}

__attribute__((target("avx512f"))) void MomentsBlockAvx512(const MomentsArgs& a) {
  const int n = a.n, D = a.dim;
  const int num_panels = (n + kPanelRows - 1) / kPanelRows;
  const __m512d var = _mm512_set1_pd(a.signal_variance);
  const __m512d minus_half = _mm512_set1_pd(-0.5);
  // Line 4 and the kernel columns: k_ij = sigma_f^2 exp(-1/2 |s_i - t_j|^2), f*_j = sum_i g_i k_ij.
  __m512d mean[V];
#pragma GCC unroll 3
  for (int v = 0; v < V; ++v) mean[v] = _mm512_setzero_pd();
  for (int i = 0; i < n; ++i) {
    const double* s = a.scaled_inputs + static_cast<std::size_t>(i) * D;
    __m512d d2[V];
#pragma GCC unroll 3
    for (int v = 0; v < V; ++v) d2[v] = _mm512_setzero_pd();
    for (int d = 0; d < D; ++d) {
      const __m512d sd = _mm512_set1_pd(s[d]);
#pragma GCC unroll 3
      for (int v = 0; v < V; ++v) {
        const __m512d diff = _mm512_sub_pd(_mm512_loadu_pd(a.queries + d * kCandidateBlock + 8 * v), sd);
        d2[v] = _mm512_fmadd_pd(diff, diff, d2[v]);
      }
    }
    const __m512d g = _mm512_set1_pd(a.grad_log_lik[i]);
    double* krow = a.kernel_block + static_cast<std::size_t>(i) * kCandidateBlock;
#pragma GCC unroll 3
    for (int v = 0; v < V; ++v) {
      const __m512d k = _mm512_mul_pd(var, Exp(_mm512_mul_pd(minus_half, d2[v])));
      _mm512_storeu_pd(krow + 8 * v, k);
      mean[v] = _mm512_fmadd_pd(g, k, mean[v]);
    }
  }
  for (int i = n; i < num_panels * kPanelRows; ++i) {
#pragma GCC unroll 3
    for (int v = 0; v < V; ++v) {
      _mm512_storeu_pd(a.kernel_block + static_cast<std::size_t>(i) * kCandidateBlock + 8 * v, _mm512_setzero_pd());
    }
  }
  // Lines 5-6: v = M k (M = L^-1 W^1/2, kPanelRows rows at a time), V* = sigma_f^2 - |v|^2.
  __m512d sq[V];
#pragma GCC unroll 3
  for (int v = 0; v < V; ++v) sq[v] = _mm512_setzero_pd();
  for (int p = 0; p < num_panels; ++p) {
    const double* panel = a.m_panels + PanelOffset(p);
    __m512d acc[kPanelRows][V];
#pragma GCC unroll 8
    for (int j = 0; j < kPanelRows; ++j) {
#pragma GCC unroll 3
      for (int v = 0; v < V; ++v) acc[j][v] = _mm512_setzero_pd();
    }
    const int columns = kPanelRows * (p + 1);
    for (int i = 0; i < columns; ++i) {
      const double* krow = a.kernel_block + static_cast<std::size_t>(i) * kCandidateBlock;
      __m512d k[V];
#pragma GCC unroll 3
      for (int v = 0; v < V; ++v) k[v] = _mm512_loadu_pd(krow + 8 * v);
#pragma GCC unroll 8
      for (int j = 0; j < kPanelRows; ++j) {
        const __m512d m = _mm512_set1_pd(panel[kPanelRows * i + j]);
#pragma GCC unroll 3
        for (int v = 0; v < V; ++v) acc[j][v] = _mm512_fmadd_pd(m, k[v], acc[j][v]);
      }
    }
#pragma GCC unroll 8
    for (int j = 0; j < kPanelRows; ++j) {
#pragma GCC unroll 3
      for (int v = 0; v < V; ++v) sq[v] = _mm512_fmadd_pd(acc[j][v], acc[j][v], sq[v]);
    }
  }
#pragma GCC unroll 3
  for (int v = 0; v < V; ++v) {
    _mm512_storeu_pd(a.mean + 8 * v, mean[v]);
    _mm512_storeu_pd(a.variance + 8 * v, _mm512_sub_pd(var, sq[v]));
  }
}

}  // namespace graspd::models::gp_internal

#else  // not x86-64 GCC/Clang: never called (PackedGpMoments::CpuSupported() is false).

namespace graspd::models::gp_internal {
void MomentsBlockAvx512(const MomentsArgs&) {}
void ExpAvx512(const double*, double*, int) {}
}  // namespace graspd::models::gp_internal

#endif
