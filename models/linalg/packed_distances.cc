#include "models/linalg/packed_distances.h"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <string_view>

#include "models/linalg/packed_kernels.h"

namespace graspd::models {
namespace {

using packed_internal::KernelArgs;

// Queries per kernel call: a multiple of both query widths (6, 8).
constexpr int kQueryBlock = 48;
static_assert(kQueryBlock % packed_internal::kAvx2QueryWidth == 0 &&
              kQueryBlock % packed_internal::kAvx512QueryWidth == 0);

// Unit roundoff of float and of bfloat16 (8 significant bits).
constexpr double kFloatU = 1.0 / (1 << 24);
constexpr double kBf16U = 1.0 / (1 << 8);
// Bound on the AMX path's subnormal flushing (header), for padded dimensions up to 2^20.
constexpr double kAmxAbsoluteError = 0x1p-100;
constexpr int kAmxMaxDimension = 1 << 20;

// Round to nearest even bfloat16 (finite inputs: the callers check).
std::uint16_t ToBf16(float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  bits += 0x7fffu + ((bits >> 16) & 1u);
  return static_cast<std::uint16_t>(bits >> 16);
}

float FromBf16(std::uint16_t h) {
  const std::uint32_t bits = static_cast<std::uint32_t>(h) << 16;
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// x = hi + lo + r: hi = bf16(x), lo = bf16(x - hi) (x - hi is exact in float), |r| <= 2^-16 |x|.
void SplitBf16(float x, std::uint16_t* hi, std::uint16_t* lo) {
  *hi = ToBf16(x);
  *lo = ToBf16(x - FromBf16(*hi));
}

// Queries r0 .. r0 + m - 1 of Q as 16 rows of kpad bf16 (packed_kernels.h), zero padded.
void PackQueriesBf16(const Eigen::MatrixXf& Q, int r0, int m, int kpad, std::vector<std::uint16_t>* hi,
                     std::vector<std::uint16_t>* lo) {
  hi->assign(static_cast<std::size_t>(packed_internal::kAmxQueryRows) * kpad, 0);
  lo->assign(hi->size(), 0);
  for (int r = 0; r < m; ++r) {
    for (int d = 0; d < Q.cols(); ++d) {
      const std::size_t at = static_cast<std::size_t>(r) * kpad + d;
      SplitBf16(Q(r0 + r, d), &(*hi)[at], &(*lo)[at]);
    }
  }
}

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

bool PackedReferences::CpuSupportsAmx() { return packed_internal::AmxUsable(); }

int PackedReferences::panel_width() const {
  return kernel_ == DistanceKernel::kAvx512 ? packed_internal::kAvx512RefWidth : packed_internal::kAvx2RefWidth;
}

int PackedReferences::query_panel_width() const {
  return kernel_ == DistanceKernel::kAvx512 ? packed_internal::kAvx512QueryWidth : packed_internal::kAvx2QueryWidth;
}

PackedReferences::PackedReferences(const Eigen::MatrixXf& X, DistanceKernel kernel)
    : X_(X), x2_(X.rowwise().squaredNorm()) {
  const int n = size(), a = dimension();
  if (kernel == DistanceKernel::kAuto) kernel = DistanceKernel::kAmx;
  if (kernel == DistanceKernel::kAmx && (!CpuSupportsAmx() || a > kAmxMaxDimension)) kernel = DistanceKernel::kAvx512;
  if (kernel == DistanceKernel::kAvx512 && !CpuSupportsAvx512()) kernel = DistanceKernel::kAvx2;
  if (kernel == DistanceKernel::kAvx2 && !CpuSupportsAvx2()) kernel = DistanceKernel::kPortable;
  if (n == 0 || a == 0) kernel = DistanceKernel::kPortable;
  kernel_ = kernel;
  if (kernel_ == DistanceKernel::kPortable) return;
  if (kernel_ == DistanceKernel::kAmx) {
    constexpr int G = packed_internal::kAmxRefGroup, KB = packed_internal::kAmxDimBlock;
    kpad_ = (a + KB - 1) / KB * KB;
    const int num_groups = (n + G - 1) / G;
    // group g, dimension pair p, reference t, half h  <-  bf16(x_{G g + t, 2 p + h})
    bf16_hi_.assign(static_cast<std::size_t>(num_groups) * kpad_ * G, 0);
    bf16_lo_.assign(bf16_hi_.size(), 0);
    for (int i = 0; i < n; ++i) {
      const int g = i / G, t = i % G;
      for (int d = 0; d < a; ++d) {
        const std::size_t at = ((static_cast<std::size_t>(g) * kpad_ / 2 + d / 2) * G + t) * 2 + d % 2;
        SplitBf16(X(i, d), &bf16_hi_[at], &bf16_lo_[at]);
      }
    }
    x2_.conservativeResize(num_groups * G);
    x2_.tail(num_groups * G - n).setZero();
    return;
  }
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
  if (kernel_ == DistanceKernel::kAmx) {
    // Inner product (packed_kernels_amx.cc): x = x_hi + x_lo + r_x with |r_x| <= 2^-16 |x|,
    // |x_lo| <= 2^-8 (1 + 2^-8) |x|; the dropped x_lo q_lo and the r terms are <= 3.1 * 2^-16
    // of |x_d q_d| each. Accumulating the 3 kpad exact bf16 products: gamma_{3 kpad}, taken
    // with 2 u per addition (the tile unit's order and internal rounding are the
    // implementation's), times sum |terms| <= 1.02 sum |x_d q_d|. Times 2 for 2 acc and
    // sum |x_d q_d| <= (|x|^2 + |q|^2) / 2. Then, as for the float kernels: float norms
    // gamma_a, the final sums 5 u, the double-to-float rounding of the inputs 4 u (1 + u) + u;
    // the subnormal flush's relative share 2^-100. Then a factor 2 of margin.
    const double a = std::max(1, dimension()), terms = 3.0 * std::max(1, kpad_);
    const double gamma_tiles = terms * 2.0 * kFloatU / (1.0 - terms * 2.0 * kFloatU);
    const double gamma_a = a * kFloatU / (1.0 - a * kFloatU);
    const double c = 3.1 * kBf16U * kBf16U + 1.02 * gamma_tiles + gamma_a + 5.0 * kFloatU +
                     4.0 * kFloatU * (1.0 + kFloatU) + kFloatU + kAmxAbsoluteError;
    return 2.0 * c;
  }
  // (2 gamma_a + 5 u) from the kernels' arithmetic, + 4 u (1 + u) from rounding the double
  // inputs to float (|x~ - q~|^2 - |x - q|^2 <= 2 |x - q| |e| + |e|^2, |e| <= u (|x| + |q|)),
  // + u for the float norms of the rounded inputs; then a factor 2 of margin.
  const double a = std::max(1, dimension());
  const double gamma = a * kFloatU / (1.0 - a * kFloatU);
  return 2.0 * (2.0 * gamma + 10.0 * kFloatU);
}

double PackedReferences::AbsoluteErrorBound() const {
  return kernel_ == DistanceKernel::kAmx ? 2.0 * kAmxAbsoluteError : 0.0;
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
  if (kernel_ == DistanceKernel::kAmx) {
    std::vector<std::uint16_t> q_hi, q_lo;
    constexpr int R = packed_internal::kAmxQueryRows, G = packed_internal::kAmxRefGroup;
    for (int r0 = 0; r0 < m; r0 += R) {
      const int bm = std::min(R, m - r0);
      PackQueriesBf16(Q, r0, bm, kpad_, &q_hi, &q_lo);
      packed_internal::AmxArgs args;
      args.groups_hi = bf16_hi_.data();
      args.groups_lo = bf16_lo_.data();
      args.num_groups = (n + G - 1) / G;
      args.n = n;
      args.kpad = kpad_;
      args.queries_hi = q_hi.data();
      args.queries_lo = q_lo.data();
      args.m = bm;
      args.x2 = x2_.data();
      args.q2 = q2.data() + r0;
      args.out = D2t->data() + static_cast<std::size_t>(r0) * n;
      packed_internal::KernelAmx(args);
    }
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
