// AMX-BF16 path of PackedReferences: the inner products x . q on the tile unit (TDPBF16PS:
// bfloat16 inputs, float accumulation), then d2 = x2 + q2 - 2 acc in float as in the other
// kernels. Every float input is split into two bfloat16, x = x_hi + x_lo (+ 2^-16 |x|), and
//   x . q ~ x_hi . q_hi + x_hi . q_lo + x_lo . q_hi
// (the dropped x_lo . q_lo is 2^-16 of |x||q|): three tile products for close to float accuracy.
// Tiles (palette 1):
//   tmm0, tmm1  C: 16 queries x 16 references of float accumulators (two reference groups);
//   tmm2, tmm3  A: 16 queries x 32 dimensions, hi and lo parts (bf16, row-major);
//   tmm4..tmm7  B: 16 dimension pairs x 16 references (bf16 pairs, the "VNNI" layout), hi and
//               lo parts of the two groups.
// One TDPBF16PS is 16 x 16 x 32 multiply-adds, 256 times the work of one AVX-512 FMA.
// The tile instructions are GCC's inline-asm macros: they need the assembler, not a -march
// flag, and run only after AmxUsable() (CPUID + the Linux permission request) returned true.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "models/linalg/packed_kernels.h"

#if defined(__x86_64__) && defined(__linux__) && (defined(__GNUC__) || defined(__clang__))
#include <cpuid.h>
#include <immintrin.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace graspd::models::packed_internal {
namespace {

constexpr int G = kAmxRefGroup;    // references per B tile
constexpr int R = kAmxQueryRows;   // queries per A tile
constexpr int KB = kAmxDimBlock;   // dimensions per tile step

// Linux: a process must ask for the AMX tile-data state before its first tile instruction
// (arch/x86/include/uapi/asm/prctl.h).
constexpr int kArchReqXcompPerm = 0x1023;
constexpr int kXfeatureXtiledata = 18;

// The tile configuration (Intel SDM Vol. 2, LDTILECFG): palette, then bytes per row and rows
// of each of the 16 tiles.
struct alignas(64) TileConfig {
  std::uint8_t palette = 1;
  std::uint8_t start_row = 0;
  std::uint8_t reserved[14] = {};
  std::uint16_t colsb[16] = {};
  std::uint8_t rows[16] = {};
};
static_assert(sizeof(TileConfig) == 64);

TileConfig MakeConfig() {
  TileConfig c;
  for (int t : {0, 1}) c.rows[t] = R, c.colsb[t] = G * sizeof(float);           // C
  for (int t : {2, 3}) c.rows[t] = R, c.colsb[t] = KB * sizeof(std::uint16_t);            // A
  for (int t : {4, 5, 6, 7}) c.rows[t] = KB / 2, c.colsb[t] = G * 2 * sizeof(std::uint16_t);  // B
  return c;
}

// d2 = max(0, x2 + q2 - 2 acc) for one 16 x 16 accumulator tile (queries r0 .. r0 + rn - 1,
// references i0 .. i0 + 15, masked beyond n).
__attribute__((target("avx512f"))) void StoreDistances(const float* acc, int i0, int rn, const AmxArgs& k) {
  const int lanes = std::min(G, k.n - i0);
  if (lanes <= 0) return;
  const __mmask16 valid = lanes >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << lanes) - 1u);
  const __m512 x2 = _mm512_loadu_ps(k.x2 + i0);
  const __m512 minus2 = _mm512_set1_ps(-2.0f);
  const __m512 zero = _mm512_setzero_ps();
  for (int j = 0; j < rn; ++j) {
    const __m512 s = _mm512_add_ps(x2, _mm512_set1_ps(k.q2[j]));
    const __m512 d2 = _mm512_max_ps(zero, _mm512_fmadd_ps(minus2, _mm512_load_ps(acc + j * G), s));
    _mm512_mask_storeu_ps(k.out + static_cast<std::size_t>(j) * k.n + i0, valid, d2);
  }
}

}  // namespace

bool AmxUsable() {
  static const bool usable = [] {
    unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
    if (!__get_cpuid_count(7, 0, &eax, &ebx, &ecx, &edx)) return false;
    const bool amx_bf16 = (edx >> 22) & 1u, amx_tile = (edx >> 24) & 1u, avx512f = (ebx >> 16) & 1u;
    if (!amx_bf16 || !amx_tile || !avx512f) return false;
    return syscall(SYS_arch_prctl, kArchReqXcompPerm, kXfeatureXtiledata) == 0;
  }();
  return usable;
}

__attribute__((target("amx-tile,amx-bf16,avx512f"))) void KernelAmx(const AmxArgs& k) {
  static const TileConfig config = MakeConfig();
  alignas(64) float acc[2][R * G];
  const std::size_t group_bytes = static_cast<std::size_t>(k.kpad / 2) * G * 2 * sizeof(std::uint16_t);
  const long a_stride = static_cast<long>(k.kpad) * sizeof(std::uint16_t);
  constexpr long kBStride = G * 2 * sizeof(std::uint16_t);
  constexpr long kCStride = G * sizeof(float);
  const int blocks = k.kpad / KB;
  const auto* hi = reinterpret_cast<const char*>(k.groups_hi);
  const auto* lo = reinterpret_cast<const char*>(k.groups_lo);
  const auto* q_hi = reinterpret_cast<const char*>(k.queries_hi);
  const auto* q_lo = reinterpret_cast<const char*>(k.queries_lo);
  // The tile macros name their operands as plain registers: make the packed inputs visible
  // in memory before the first load.
  __asm__ volatile("" ::: "memory");
  _tile_loadconfig(&config);
  for (int g = 0; g < k.num_groups; g += 2) {
    const bool pair = g + 1 < k.num_groups;
    const std::size_t g0 = g * group_bytes, g1 = (g + 1) * group_bytes;
    _tile_zero(0);
    _tile_zero(1);
    for (int b = 0; b < blocks; ++b) {
      // c_jt += sum over the 32 dimensions of block b of q_{j,d} x_{16 g + t, d} (three parts)
      const std::size_t a_off = static_cast<std::size_t>(b) * KB * sizeof(std::uint16_t);
      const std::size_t b_off = static_cast<std::size_t>(b) * (KB / 2) * kBStride;
      _tile_loadd(2, q_hi + a_off, a_stride);
      _tile_loadd(3, q_lo + a_off, a_stride);
      _tile_loadd(4, hi + g0 + b_off, kBStride);
      _tile_loadd(5, lo + g0 + b_off, kBStride);
      _tile_dpbf16ps(0, 2, 4);
      _tile_dpbf16ps(0, 2, 5);
      _tile_dpbf16ps(0, 3, 4);
      if (pair) {
        _tile_loadd(6, hi + g1 + b_off, kBStride);
        _tile_loadd(7, lo + g1 + b_off, kBStride);
        _tile_dpbf16ps(1, 2, 6);
        _tile_dpbf16ps(1, 2, 7);
        _tile_dpbf16ps(1, 3, 6);
      }
    }
    _tile_stored(0, acc[0], kCStride);
    if (pair) _tile_stored(1, acc[1], kCStride);
    StoreDistances(acc[0], g * G, k.m, k);
    if (pair) StoreDistances(acc[1], (g + 1) * G, k.m, k);
  }
  _tile_release();
}

}  // namespace graspd::models::packed_internal

#else
namespace graspd::models::packed_internal {
bool AmxUsable() { return false; }
void KernelAmx(const AmxArgs&) {}  // never selected: AmxUsable() is false
}  // namespace graspd::models::packed_internal
#endif
