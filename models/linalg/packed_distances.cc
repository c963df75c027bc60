#include "models/linalg/packed_distances.h"

#include <algorithm>
#include <cstddef>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define GRASPD_AVX2_KERNEL 1
#include <immintrin.h>
#endif

namespace graspd::models {
namespace {

constexpr int kRefPanel = 16;    // reference rows per panel (two 8-float vectors)
constexpr int kQueryPanel = 6;   // queries per micro-kernel call
constexpr int kRefChunk = 8;     // panels kept hot while every query panel passes over them

#ifdef GRASPD_AVX2_KERNEL
// D2t(i, r) = x2_i + q2_r - 2 sum_d x_id q_rd over one block of m queries.
// `panels`: num_panels x a x 16 (dimension-major), `qpack`: ceil(m / 6) x a x 6, `x2` padded
// to num_panels * 16, `out`: n x m column-major.
__attribute__((target("avx2,fma"))) void KernelAvx2(const float* panels, int num_panels, int n, int a,
                                                     const float* qpack, int m, const float* x2, const float* q2,
                                                     float* out) {
  const int num_qp = (m + kQueryPanel - 1) / kQueryPanel;
  alignas(32) float tmp[kRefPanel];
  // Accumulators leave registers only here, after the d loop (a variable index into lo / hi
  // would make the compiler keep them in memory inside the loop).
  alignas(32) float acc[kQueryPanel][kRefPanel];
  const __m256 minus2 = _mm256_set1_ps(-2.0f);
  const __m256 zero = _mm256_setzero_ps();
  for (int c0 = 0; c0 < num_panels; c0 += kRefChunk) {
    const int c1 = std::min(num_panels, c0 + kRefChunk);
    for (int qp = 0; qp < num_qp; ++qp) {
      const float* Q = qpack + static_cast<std::size_t>(qp) * a * kQueryPanel;
      const int r0 = qp * kQueryPanel;
      const int rn = std::min(kQueryPanel, m - r0);
      for (int p = c0; p < c1; ++p) {
        const float* P = panels + static_cast<std::size_t>(p) * a * kRefPanel;
        __m256 lo[kQueryPanel], hi[kQueryPanel];
        for (int j = 0; j < kQueryPanel; ++j) lo[j] = hi[j] = _mm256_setzero_ps();
        // acc_tj += x_{16p + t, d} q_{r0 + j, d}
        for (int d = 0; d < a; ++d) {
          const __m256 v0 = _mm256_loadu_ps(P + d * kRefPanel);
          const __m256 v1 = _mm256_loadu_ps(P + d * kRefPanel + 8);
          const float* qd = Q + d * kQueryPanel;
          for (int j = 0; j < kQueryPanel; ++j) {
            const __m256 b = _mm256_broadcast_ss(qd + j);
            lo[j] = _mm256_fmadd_ps(v0, b, lo[j]);
            hi[j] = _mm256_fmadd_ps(v1, b, hi[j]);
          }
        }
        for (int j = 0; j < kQueryPanel; ++j) {
          _mm256_store_ps(acc[j], lo[j]);
          _mm256_store_ps(acc[j] + 8, hi[j]);
        }
        const int i0 = p * kRefPanel;
        const int in = std::min(kRefPanel, n - i0);
        const __m256 x2lo = _mm256_loadu_ps(x2 + i0), x2hi = _mm256_loadu_ps(x2 + i0 + 8);
        for (int j = 0; j < rn; ++j) {
          const __m256 q2j = _mm256_set1_ps(q2[r0 + j]);
          // d2 = max(0, x2 + q2 - 2 acc)
          const __m256 dlo =
              _mm256_max_ps(zero, _mm256_fmadd_ps(minus2, _mm256_load_ps(acc[j]), _mm256_add_ps(x2lo, q2j)));
          const __m256 dhi =
              _mm256_max_ps(zero, _mm256_fmadd_ps(minus2, _mm256_load_ps(acc[j] + 8), _mm256_add_ps(x2hi, q2j)));
          float* col = out + static_cast<std::size_t>(r0 + j) * n + i0;
          if (in == kRefPanel) {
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

bool CpuHasAvx2Fma() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#endif

}  // namespace

bool PackedReferences::CpuSupportsAvx2() {
#ifdef GRASPD_AVX2_KERNEL
  static const bool has = CpuHasAvx2Fma();
  return has;
#else
  return false;
#endif
}

PackedReferences::PackedReferences(const Eigen::MatrixXf& X, bool allow_simd)
    : X_(X), x2_(X.rowwise().squaredNorm()) {
  const int n = size(), a = dimension();
  if (!allow_simd || !CpuSupportsAvx2() || n == 0 || a == 0) return;
  const int num_panels = (n + kRefPanel - 1) / kRefPanel;
  // panel p, dimension d, lane t  <-  x_{16p + t, d}   (zero for padding rows)
  panels_.assign(static_cast<std::size_t>(num_panels) * a * kRefPanel, 0.0f);
  for (int i = 0; i < n; ++i) {
    const int p = i / kRefPanel, t = i % kRefPanel;
    for (int d = 0; d < a; ++d) panels_[(static_cast<std::size_t>(p) * a + d) * kRefPanel + t] = X(i, d);
  }
  x2_.conservativeResize(num_panels * kRefPanel);
  x2_.tail(num_panels * kRefPanel - n).setZero();
}

void PackedReferences::SquaredDistances(const Eigen::MatrixXf& Q, Eigen::MatrixXf* D2t) const {
  const int n = size(), m = static_cast<int>(Q.rows()), a = dimension();
  D2t->resize(n, m);
  if (n == 0 || m == 0) return;
  const Eigen::VectorXf q2 = Q.rowwise().squaredNorm();
#ifdef GRASPD_AVX2_KERNEL
  if (uses_simd()) {
    // Pack the queries: panel qp, dimension d, lane j  <-  q_{6 qp + j, d}.
    const int num_qp = (m + kQueryPanel - 1) / kQueryPanel;
    std::vector<float> qpack(static_cast<std::size_t>(num_qp) * a * kQueryPanel, 0.0f);
    for (int r = 0; r < m; ++r) {
      const int qp = r / kQueryPanel, j = r % kQueryPanel;
      for (int d = 0; d < a; ++d) qpack[(static_cast<std::size_t>(qp) * a + d) * kQueryPanel + j] = Q(r, d);
    }
    const int num_panels = (n + kRefPanel - 1) / kRefPanel;
    KernelAvx2(panels_.data(), num_panels, n, a, qpack.data(), m, x2_.data(), q2.data(), D2t->data());
    return;
  }
#endif
  // D2^T = |x|^2 1^T + 1 |q|^2^T - 2 X Q^T, clamped at 0.
  D2t->noalias() = -2.0f * X_ * Q.transpose();
  D2t->colwise() += x2_.head(n);
  D2t->rowwise() += q2.transpose();
  *D2t = D2t->cwiseMax(0.0f);
}

}  // namespace graspd::models
