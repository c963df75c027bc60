#include "models/linalg/packed_distances.h"

#include <algorithm>
#include <cstddef>
#include <string_view>

#include "models/linalg/packed_kernels.h"

namespace graspd::models {
namespace {

using packed_internal::KernelArgs;

// Queries per kernel call: a multiple of both query widths (6, 8).
constexpr int kQueryBlock = 48;
static_assert(kQueryBlock % packed_internal::kAvx2QueryWidth == 0 &&
              kQueryBlock % packed_internal::kAvx512QueryWidth == 0);

// Unit roundoff of float.
constexpr double kFloatU = 1.0 / (1 << 24);

bool CpuHas(const char* what) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  if (std::string_view(what) == "avx2") return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return __builtin_cpu_supports("avx512f");
#else
  (void)what;
  return false;
#endif
}

// Packs rows r0 .. r0 + m - 1 of Q: panel qp, dimension d, lane j  <-  q_{r0 + QW qp + j, d}.
void PackQueries(const Eigen::MatrixXf& Q, int r0, int m, int qw, std::vector<float>* qpack) {
  const int a = static_cast<int>(Q.cols());
  const int num_qp = (m + qw - 1) / qw;
  qpack->assign(static_cast<std::size_t>(num_qp) * a * qw, 0.0f);
  for (int d = 0; d < a; ++d) {
    for (int r = 0; r < m; ++r) {
      (*qpack)[(static_cast<std::size_t>(r / qw) * a + d) * qw + r % qw] = Q(r0 + r, d);
    }
  }
}

}  // namespace

bool PackedReferences::CpuSupportsAvx2() {
  static const bool has = CpuHas("avx2");
  return has;
}

bool PackedReferences::CpuSupportsAvx512() {
  static const bool has = CpuHas("avx512f");
  return has;
}

int PackedReferences::panel_width() const {
  return kernel_ == DistanceKernel::kAvx512 ? packed_internal::kAvx512RefWidth : packed_internal::kAvx2RefWidth;
}

int PackedReferences::query_panel_width() const {
  return kernel_ == DistanceKernel::kAvx512 ? packed_internal::kAvx512QueryWidth : packed_internal::kAvx2QueryWidth;
}

PackedReferences::PackedReferences(const Eigen::MatrixXf& X, DistanceKernel kernel)
    : X_(X), x2_(X.rowwise().squaredNorm()) {
  const int n = size(), a = dimension();
  if (kernel == DistanceKernel::kAuto) kernel = DistanceKernel::kAvx512;
  if (kernel == DistanceKernel::kAvx512 && !CpuSupportsAvx512()) kernel = DistanceKernel::kAvx2;
  if (kernel == DistanceKernel::kAvx2 && !CpuSupportsAvx2()) kernel = DistanceKernel::kPortable;
  if (n == 0 || a == 0) kernel = DistanceKernel::kPortable;
  kernel_ = kernel;
  if (kernel_ == DistanceKernel::kPortable) return;
  const int W = panel_width();
  const int num_panels = (n + W - 1) / W;
  // panel p, dimension d, lane t  <-  x_{W p + t, d}   (zero for padding rows)
  panels_.assign(static_cast<std::size_t>(num_panels) * a * W, 0.0f);
  for (int i = 0; i < n; ++i) {
    const int p = i / W, t = i % W;
    for (int d = 0; d < a; ++d) panels_[(static_cast<std::size_t>(p) * a + d) * W + t] = X(i, d);
  }
  x2_.conservativeResize(num_panels * W);
  x2_.tail(num_panels * W - n).setZero();
}

double PackedReferences::ErrorBoundFactor() const {
  // (2 gamma_a + 5 u) from the kernels' arithmetic, + 4 u (1 + u) from rounding the double
  // inputs to float (|x~ - q~|^2 - |x - q|^2 <= 2 |x - q| |e| + |e|^2, |e| <= u (|x| + |q|)),
  // + u for the float norms of the rounded inputs; then a factor 2 of margin.
  const double a = std::max(1, dimension());
  const double gamma = a * kFloatU / (1.0 - a * kFloatU);
  return 2.0 * (2.0 * gamma + 10.0 * kFloatU);
}

void PackedReferences::SquaredDistances(const Eigen::MatrixXf& Q, Eigen::MatrixXf* D2t) const {
  const int n = size(), m = static_cast<int>(Q.rows()), a = dimension();
  D2t->resize(n, m);
  if (n == 0 || m == 0) return;
  const Eigen::VectorXf q2 = Q.rowwise().squaredNorm();
  if (kernel_ == DistanceKernel::kPortable) {
    // D2^T = |x|^2 1^T + 1 |q|^2^T - 2 X Q^T, clamped at 0.
    D2t->noalias() = -2.0f * X_ * Q.transpose();
    D2t->colwise() += x2_.head(n);
    D2t->rowwise() += q2.transpose();
    *D2t = D2t->cwiseMax(0.0f);
    return;
  }
  std::vector<float> qpack;
  for (int r0 = 0; r0 < m; r0 += kQueryBlock) {
    const int bm = std::min(kQueryBlock, m - r0);
    PackQueries(Q, r0, bm, query_panel_width(), &qpack);
    KernelArgs args;
    args.panels = panels_.data();
    args.num_panels = (n + panel_width() - 1) / panel_width();
    args.n = n;
    args.a = a;
    args.qpack = qpack.data();
    args.m = bm;
    args.x2 = x2_.data();
    args.q2 = q2.data() + r0;
    args.out = D2t->data() + static_cast<std::size_t>(r0) * n;
    if (kernel_ == DistanceKernel::kAvx512) {
      packed_internal::KernelAvx512(args);
    } else {
      packed_internal::KernelAvx2(args);
    }
  }
}

}  // namespace graspd::models
