#include "models/gp/packed_gp_moments.h"

#include <algorithm>
#include <cstddef>

#include "models/gp/gp_moments_internal.h"

namespace graspd::models {

using gp_internal::kCandidateBlock;
using gp_internal::kPanelRows;

bool PackedGpMoments::CpuSupported() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") != 0;
  }();
  return has;
#else
  return false;
#endif
}

PackedGpMoments::PackedGpMoments(const Eigen::MatrixXd& X, const ArdSeKernel& kernel,
                                 const Eigen::VectorXd& grad_log_lik, const Eigen::VectorXd& sqrt_w,
                                 const Eigen::MatrixXd& L)
    : n_(static_cast<int>(X.rows())),
      dim_(static_cast<int>(X.cols())),
      signal_variance_(kernel.signal_variance()),
      inv_length_scales_(kernel.length_scales().cwiseInverse()) {
  scaled_inputs_.resize(static_cast<std::size_t>(n_) * dim_);
  for (int i = 0; i < n_; ++i) {
    for (int d = 0; d < dim_; ++d) scaled_inputs_[static_cast<std::size_t>(i) * dim_ + d] = X(i, d) * inv_length_scales_[d];
  }
  grad_log_lik_.assign(grad_log_lik.data(), grad_log_lik.data() + n_);
  // M = L^-1 diag(W^1/2): column i of L^-1 scaled by sqrt_w_i (lower triangular).
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n_, n_);
  L.triangularView<Eigen::Lower>().solveInPlace(M);
  M = M * sqrt_w.asDiagonal();
  const int num_panels = (n_ + kPanelRows - 1) / kPanelRows;
  m_panels_.assign(gp_internal::PanelOffset(num_panels), 0.0);
  for (int p = 0; p < num_panels; ++p) {
    double* panel = m_panels_.data() + gp_internal::PanelOffset(p);
    for (int j = 0; j < kPanelRows; ++j) {
      const int r = kPanelRows * p + j;
      if (r >= n_) break;
      for (int i = 0; i <= r; ++i) panel[kPanelRows * i + j] = M(r, i);
    }
  }
}

void PackedGpMoments::Compute(const Eigen::MatrixXd& Xs, Eigen::VectorXd* mean, Eigen::VectorXd* variance) const {
  const int m = static_cast<int>(Xs.rows());
  mean->resize(m);
  variance->resize(m);
  const int num_panels = (n_ + kPanelRows - 1) / kPanelRows;
  std::vector<double> queries(static_cast<std::size_t>(dim_) * kCandidateBlock);
  std::vector<double> kernel_block(static_cast<std::size_t>(num_panels) * kPanelRows * kCandidateBlock);
  double block_mean[kCandidateBlock], block_variance[kCandidateBlock];
  gp_internal::MomentsArgs args;
  args.n = n_;
  args.dim = dim_;
  args.signal_variance = signal_variance_;
  args.scaled_inputs = scaled_inputs_.data();
  args.grad_log_lik = grad_log_lik_.data();
  args.m_panels = m_panels_.data();
  args.queries = queries.data();
  args.kernel_block = kernel_block.data();
  args.mean = block_mean;
  args.variance = block_variance;
  for (int j0 = 0; j0 < m; j0 += kCandidateBlock) {
    const int count = std::min(kCandidateBlock, m - j0);
    std::fill(queries.begin(), queries.end(), 0.0);
    for (int d = 0; d < dim_; ++d) {
      for (int j = 0; j < count; ++j) queries[static_cast<std::size_t>(d) * kCandidateBlock + j] = Xs(j0 + j, d) * inv_length_scales_[d];
    }
    gp_internal::MomentsBlockAvx512(args);
    for (int j = 0; j < count; ++j) {
      (*mean)[j0 + j] = block_mean[j];
      (*variance)[j0 + j] = std::max(0.0, block_variance[j]);
    }
  }
}

}  // namespace graspd::models
