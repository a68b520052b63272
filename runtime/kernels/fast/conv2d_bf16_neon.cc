// bf16 compute conv on aarch64 with BFDOT, bitwise ref::Conv2dBf16 with
// Bf16Dot::kBfdot (kernels/conv2d_bf16.h). A tile of R output pixels x one
// 16-channel block keeps 4R fp32x4 accumulators (R = 5: 20, with 5 pixel
// vectors and 4 weight vectors, 29 of the 32 registers): per 4 value pairs of
// a kernel row, one vector load per pixel, then per pair four weight vectors
// (4 channels x the pair each) against each pixel's lane (vbfdotq_laneq_f32,
// whose lane step is BfdotPair's). Fewer than 4 pairs left, and an odd row's
// last value with a zero, are broadcast one pair at a time. Windows, border
// rows and the walk over tiles are conv_window.h's and direct_tiles.h's, as in
// the x86 bf16 conv, on the same PackConvRowPairs weights. The functions carry
// the BF16 target themselves; the kernel table holds them only at armv86.
#include "kernels/conv2d_bf16.h"

#if defined(__aarch64__)
#include <arm_neon.h>

#include <cstring>

#include "kernels/fast/direct_tiles.h"
#include "kernels/packing/weight_packing.h"

#define HYDRA_BFDOT_TARGET __attribute__((target("arch=armv8.2-a+bf16")))
#define HYDRA_BFDOT HYDRA_BFDOT_TARGET __attribute__((always_inline)) inline

namespace hydra::fast {
namespace {

constexpr int kPairValues = 2 * kConvBlock;  // one pair's weights for a block
constexpr int kVectors = kConvBlock / 4;     // fp32x4 accumulators per pixel and block

HYDRA_BFDOT bfloat16x8_t Load(const uint16_t* p) { return vreinterpretq_bf16_u16(vld1q_u16(p)); }

// The pair at p in every lane.
HYDRA_BFDOT bfloat16x8_t Broadcast(const uint16_t* p) {
  uint32_t pair;
  std::memcpy(&pair, p, sizeof pair);
  return vreinterpretq_bf16_u32(vdupq_n_u32(pair));
}

// Pair L of each pixel vector against pair L's weights (w: the first of 4 pairs).
template <int L, int R>
HYDRA_BFDOT void Step(const uint16_t* w, const bfloat16x8_t (&x)[R],
                      float32x4_t (&acc)[R][kVectors]) {
  bfloat16x8_t wv[kVectors];
  for (int v = 0; v < kVectors; ++v) wv[v] = Load(w + L * kPairValues + 8 * v);
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < kVectors; ++v) acc[r][v] = vbfdotq_laneq_f32(acc[r][v], wv[v], x[r], L);
}

// One pair of each pixel's row (x[r] + 2 j) against its weights, broadcast.
template <int R>
HYDRA_BFDOT void OnePair(const uint16_t* w, const uint16_t* const (&x)[R], int value,
                         float32x4_t (&acc)[R][kVectors]) {
  bfloat16x8_t wv[kVectors];
  for (int v = 0; v < kVectors; ++v) wv[v] = Load(w + 8 * v);
  for (int r = 0; r < R; ++r) {
    const bfloat16x8_t xr = Broadcast(x[r] + value);
    for (int v = 0; v < kVectors; ++v) acc[r][v] = vbfdotq_f32(acc[r][v], wv[v], xr);
  }
}

// acc[r] = BfdotPair steps over the n whole pairs of each pixel's row.
template <int R>
HYDRA_BFDOT void Pairs(int n, const uint16_t* w, const uint16_t* const (&x)[R],
                       float32x4_t (&acc)[R][kVectors]) {
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    bfloat16x8_t xv[R];
    for (int r = 0; r < R; ++r) xv[r] = Load(x[r] + 2 * j);
    const uint16_t* wj = w + static_cast<size_t>(j) * kPairValues;
    Step<0>(wj, xv, acc);
    Step<1>(wj, xv, acc);
    Step<2>(wj, xv, acc);
    Step<3>(wj, xv, acc);
  }
  for (; j < n; ++j) OnePair<R>(w + static_cast<size_t>(j) * kPairValues, x, 2 * j, acc);
}

struct BfdotConv : Bf16ConvOperands {
  static constexpr int kWideTilePixels = 5, kWideTileBlocks = 1;

  template <int R, int NB>
  HYDRA_BFDOT_TARGET void Tile(int p0, int block) const {
    static_assert(NB == 1, "one block per tile");
    const int k = s.kernel, row = k * s.in_channels, pairs = ConvRowPairs(s);
    const TileWindows<uint16_t, R> windows(s, in, p0);
    const uint16_t* w = weight + static_cast<size_t>(block) * k * pairs * kPairValues;
    float32x4_t acc[R][kVectors];
    for (int r = 0; r < R; ++r)
      for (int v = 0; v < kVectors; ++v) acc[r][v] = vdupq_n_f32(0.f);
    alignas(64) uint16_t buffer[R][kDirectConvMaxRow];
    for (int ky = 0; ky < k; ++ky) {
      const uint16_t* x[R];
      windows.Rows(s, ky, buffer, x);
      const uint16_t* wrow = w + static_cast<size_t>(ky) * pairs * kPairValues;
      Pairs<R>(row / 2, wrow, x, acc);
      if (row % 2 !=
          0) {  // the last value and an appended zero (not read: it may lie past the map)
        uint16_t last[R][2] = {};
        const uint16_t* xl[R];
        for (int r = 0; r < R; ++r) {
          last[r][0] = x[r][row - 1];
          xl[r] = last[r];
        }
        OnePair<R>(wrow + static_cast<size_t>(row / 2) * kPairValues, xl, 0, acc);
      }
    }
    const int oc0 = block * kConvBlock;
    for (int r = 0; r < R; ++r) {
      const size_t o = static_cast<size_t>(p0 + r) * s.out_channels + oc0;
      for (int v = 0; v < kVectors; ++v) {
        float32x4_t y = acc[r][v];
        if (e.bias) y = vaddq_f32(y, vld1q_f32(e.bias + oc0 + 4 * v));
        if (e.residual) y = vaddq_f32(y, vld1q_f32(e.residual + o + 4 * v));
        if (e.relu) y = vbslq_f32(vcltzq_f32(y), vdupq_n_f32(0.f), y);  // y < 0 ? 0 : y
        vst1q_f32(out + o + 4 * v, y);
      }
    }
  }

  template <int R, int NB>
  HYDRA_BFDOT_TARGET __attribute__((flatten, noinline)) static void Blocks(const BfdotConv& c,
                                                                           int p0, int p1,
                                                                           int block) {
    TilePixels<BfdotConv, R, NB>(c, p0, p1, block);
  }
};

}  // namespace

HYDRA_BFDOT_TARGET void Conv2dBf16BfdotRange(const ConvShape& s, const uint16_t* in,
                                             const uint16_t* weight, const ConvEpilogue& e, int p0,
                                             int p1, int block0, int block1, float* out) {
  WalkTiles(BfdotConv{{s, in, weight, e, out}}, p0, p1, block0, block1);
}

}  // namespace hydra::fast
#endif  // __aarch64__
