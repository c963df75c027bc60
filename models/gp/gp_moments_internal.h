#pragma once
// Kernel interface of PackedGpMoments (packed_gp_moments.h). Internal to models/gp.
//
// M = L^-1 diag(W^1/2) (n x n, lower triangular) is stored in panels of R = kPanelRows rows:
// panel p holds rows Rp .. Rp + R - 1 for columns i = 0 .. Rp + R - 1, R doubles per column,
//   m_panels[PanelOffset(p) + R i + j] = M(Rp + j, i)   (0 where i > Rp + j or Rp + j >= n),
// so a panel is read front to back while its R rows accumulate together (R rows x 24
// candidates = 24 accumulator registers; 8 rows measured ~30 % faster than 4, as fast as 6).

#include <cstddef>

namespace graspd::models::gp_internal {

constexpr int kPanelRows = 8;
constexpr int kCandidateBlock = 24;  // three 8-double vectors

/// Offset of panel p in m_panels.
inline std::size_t PanelOffset(int p) {
  return static_cast<std::size_t>(kPanelRows) * kPanelRows * p * (p + 1) / 2;
}

struct MomentsArgs {
  int n = 0;                         // training points
  int dim = 0;                       // input dimension D
  double signal_variance = 0.0;      // sigma_f^2
  const double* scaled_inputs = nullptr;  // n x D row-major, x_i / l
  const double* grad_log_lik = nullptr;   // n
  const double* m_panels = nullptr;       // ceil(n / R) panels
  const double* queries = nullptr;   // D x kCandidateBlock, x*_j,d / l_d (padding lanes 0)
  double* kernel_block = nullptr;    // scratch: (R ceil(n / R)) x kCandidateBlock
  double* mean = nullptr;            // kCandidateBlock outputs
  double* variance = nullptr;        // kCandidateBlock outputs (unclamped)
};

/// One block of kCandidateBlock candidates. Compiled with the avx512f target attribute.
void MomentsBlockAvx512(const MomentsArgs& args);

/// y[i] = exp(x[i]) by the vectorized routine of MomentsBlockAvx512 (for tests).
void ExpAvx512(const double* x, double* y, int count);

}  // namespace graspd::models::gp_internal
