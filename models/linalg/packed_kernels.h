#pragma once
// Micro-kernels of PackedReferences (packed_distances.h), one file per instruction set, each
// compiled with a function target attribute and called only when the CPU supports it.
// Internal to models/linalg.

#include <cstdint>

#include "models/linalg/packed_distances.h"

namespace graspd::models::packed_internal {

/// One block of queries against every reference panel.
struct KernelArgs {
  const float* panels = nullptr;  // num_panels x a x W (dimension-major), W = the kernel's width
  int num_panels = 0;
  int n = 0;                      // references (rows of the last panel beyond n are padding)
  int a = 0;                      // dimension
  const float* qpack = nullptr;   // ceil(m / QW) x a x QW, QW = the kernel's query width
  int m = 0;                      // queries in the block
  const float* x2 = nullptr;      // num_panels * W, |x_i|^2 (padding 0)
  const float* q2 = nullptr;      // m, |q_r|^2
  float* out = nullptr;            // out[r * n + i] = d2(i, r), n x m column-major
};

constexpr int kAvx2RefWidth = 16, kAvx2QueryWidth = 6;
constexpr int kAvx512RefWidth = 48, kAvx512QueryWidth = 8;

void KernelAvx2(const KernelArgs& args);
void KernelAvx512(const KernelArgs& args);

/// AMX-BF16: each float x split as x_hi = bf16(x), x_lo = bf16(x - x_hi). References in
/// groups of 16, dimensions zero-padded to kpad (a multiple of 32); group g holds kpad / 2 rows
/// of 16 pairs: groups_hi[((g * kpad / 2) + p) * 32 + 2 t + h] = hi part of x_{16 g + t, 2 p + h}
/// (groups_lo alike). Queries: 16 rows of kpad bf16 (rows beyond m are zero), hi and lo.
struct AmxArgs {
  const std::uint16_t* groups_hi = nullptr;
  const std::uint16_t* groups_lo = nullptr;
  int num_groups = 0;
  int n = 0;                          // references
  int kpad = 0;                       // padded dimension
  const std::uint16_t* queries_hi = nullptr;
  const std::uint16_t* queries_lo = nullptr;
  int m = 0;                          // queries in the block (<= kAmxQueryRows)
  const float* x2 = nullptr;          // num_groups * 16, |x_i|^2 of the float rows (padding 0)
  const float* q2 = nullptr;          // m, |q_r|^2 of the float rows
  float* out = nullptr;               // out[r * n + i] = d2(i, r)
};

constexpr int kAmxRefGroup = 16, kAmxQueryRows = 16, kAmxDimBlock = 32;

/// CPUID reports AMX-TILE, AMX-BF16 and AVX-512F, and Linux granted the tile-data state to
/// this process (asked once).
bool AmxUsable();
void KernelAmx(const AmxArgs& args);

}  // namespace graspd::models::packed_internal
