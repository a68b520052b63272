// bf16 compute conv with AVX512_BF16, bitwise ref::Conv2dBf16
// (kernels/conv2d_bf16.h). A tile of R output pixels x NB 16-channel blocks
// keeps R x NB fp32 vectors: per value pair of a kernel row, NB weight
// vectors (16 channels x the pair) are loaded once and each pixel's pair is
// broadcast against them by VDPBF16PS, whose lane steps are DotBf16Pair's.
// An odd row's last pair is its last value and a zero, as the packed weights'
// zero. Windows and border rows are conv_window.h's, as in the fp32 direct
// conv; the walk over tiles is direct_tiles.h's, shared with the int8 conv.
// The functions carry the AVX512_BF16 target themselves; the kernel table
// holds them only at the avx512bf16 level.
#include "kernels/conv2d_bf16.h"
#include "kernels/kernel_table.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <cstring>

#include "kernels/bfloat16.h"
#include "kernels/fast/direct_tiles.h"
#include "kernels/packing/weight_packing.h"

#define HYDRA_BF16_TARGET __attribute__((target("avx512f,avx512bw,avx512vl,avx512bf16")))
#define HYDRA_BF16 HYDRA_BF16_TARGET __attribute__((always_inline)) inline

namespace hydra::fast {
namespace {

constexpr int kPairValues = 2 * kConvBlock;  // one pair's weights for a block

// The pair at p as one dword (the even element in its low half).
HYDRA_BF16 __m512bh Broadcast(const uint16_t* p) {
  uint32_t pair;
  std::memcpy(&pair, p, sizeof pair);
  return (__m512bh)_mm512_set1_epi32(static_cast<int>(pair));
}

// acc[r][v] = DotBf16Pair steps over pairs [0, n) of each pixel's row.
template <int R, int NB>
HYDRA_BF16 void Pairs(int n, const uint16_t* const (&w)[NB], const uint16_t* const (&x)[R],
                      __m512 (&acc)[R][NB]) {
  for (int j = 0; j < n; ++j) {
    __m512bh wv[NB];
    for (int v = 0; v < NB; ++v)
      wv[v] = (__m512bh)_mm512_loadu_si512(w[v] + static_cast<size_t>(j) * kPairValues);
    for (int r = 0; r < R; ++r) {
      const __m512bh xr = Broadcast(x[r] + 2 * j);
      for (int v = 0; v < NB; ++v) acc[r][v] = _mm512_dpbf16_ps(acc[r][v], wv[v], xr);
    }
  }
}

// One conv range; tiles as direct_tiles.h walks them.
struct Bf16Conv : Bf16ConvOperands {
  static constexpr int kWideTilePixels = fast::kWideTilePixels,
                       kWideTileBlocks = fast::kWideTileBlocks;

  template <int R, int NB>
  HYDRA_BF16_TARGET void Tile(int p0, int block) const {
    const int k = s.kernel, row = k * s.in_channels, pairs = ConvRowPairs(s);
    const TileWindows<uint16_t, R> windows(s, in, p0);
    const uint16_t* w[NB];
    for (int v = 0; v < NB; ++v)
      w[v] = weight + static_cast<size_t>(block + v) * k * pairs * kPairValues;
    __m512 acc[R][NB];
    for (int r = 0; r < R; ++r)
      for (int v = 0; v < NB; ++v) acc[r][v] = _mm512_setzero_ps();
    alignas(64) uint16_t buffer[R][kDirectConvMaxRow];
    for (int ky = 0; ky < k; ++ky) {
      const uint16_t* x[R];
      windows.Rows(s, ky, buffer, x);
      const uint16_t* wrow[NB];
      for (int v = 0; v < NB; ++v) wrow[v] = w[v] + static_cast<size_t>(ky) * pairs * kPairValues;
      Pairs<R, NB>(row / 2, wrow, x, acc);
      if (row % 2 !=
          0) {  // the last value and an appended zero (not read: it may lie past the map)
        __m512bh wv[NB];
        for (int v = 0; v < NB; ++v)
          wv[v] =
              (__m512bh)_mm512_loadu_si512(wrow[v] + static_cast<size_t>(row / 2) * kPairValues);
        for (int r = 0; r < R; ++r) {
          const __m512bh xr = (__m512bh)_mm512_set1_epi32(x[r][row - 1]);
          for (int v = 0; v < NB; ++v) acc[r][v] = _mm512_dpbf16_ps(acc[r][v], wv[v], xr);
        }
      }
    }
    const int oc0 = block * kConvBlock;
    const __m512 zero = _mm512_setzero_ps();
    for (int r = 0; r < R; ++r) {
      const size_t o = static_cast<size_t>(p0 + r) * s.out_channels + oc0;
      for (int v = 0; v < NB; ++v) {
        __m512 y = acc[r][v];
        if (e.bias) y = _mm512_add_ps(y, _mm512_loadu_ps(e.bias + oc0 + v * kConvBlock));
        if (e.residual) y = _mm512_add_ps(y, _mm512_loadu_ps(e.residual + o + v * kConvBlock));
        if (e.relu) y = _mm512_mask_mov_ps(y, _mm512_cmp_ps_mask(y, zero, _CMP_LT_OQ), zero);
        _mm512_storeu_ps(out + o + v * kConvBlock, y);
      }
    }
  }

  template <int R, int NB>
  HYDRA_BF16_TARGET __attribute__((flatten, noinline)) static void Blocks(const Bf16Conv& c, int p0,
                                                                          int p1, int block) {
    TilePixels<Bf16Conv, R, NB>(c, p0, p1, block);
  }
};

}  // namespace

__attribute__((target("avx512f,avx512bw,avx512vl"))) void RoundToBf16(size_t n, const float* in,
                                                                      uint16_t* out) {
  for (size_t i = 0; i < n; ++i) out[i] = FloatToBf16(in[i]);
}

HYDRA_BF16_TARGET void Conv2dBf16Range(const ConvShape& s, const uint16_t* in,
                                       const uint16_t* weight, const ConvEpilogue& e, int p0,
                                       int p1, int block0, int block1, float* out) {
  WalkTiles(Bf16Conv{{s, in, weight, e, out}}, p0, p1, block0, block1);
}

}  // namespace hydra::fast
#else
namespace hydra::fast {
void RoundToBf16(size_t n, const float* in, uint16_t* out) { ref::RoundToBf16(n, in, out); }
}  // namespace hydra::fast
#endif  // x86-64

namespace hydra {

void InitConvBf16(CpuLevel level, KernelTable* t) {
#if defined(__x86_64__) && defined(__GNUC__)
  t->conv_bf16 = HasAvx512Bf16(level) ? fast::Conv2dBf16Range : nullptr;
  t->conv_bf16_isa = HasAvx512Bf16(level) ? "avx512bf16" : "reference";
#elif defined(__aarch64__)
  t->conv_bf16 = HasArmv86(level) ? fast::Conv2dBf16MmlaRange : nullptr;
  t->conv_bf16_isa = HasArmv86(level) ? "bfmmla neon" : "reference";
  if (HasArmv86(level)) {
    t->bf16_dot = Bf16Dot::kBfdot;
    t->bf16_layout = Bf16Layout::kRowQuads;
  }
#else
  (void)level;
  t->conv_bf16 = nullptr;
  t->conv_bf16_isa = "reference";
#endif
}

}  // namespace hydra
