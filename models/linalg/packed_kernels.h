#pragma once
// Micro-kernels of PackedReferences (packed_distances.h), one file per instruction set, each
// compiled with a function target attribute and called only when the CPU supports it.
// Internal to models/linalg.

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

}  // namespace graspd::models::packed_internal
