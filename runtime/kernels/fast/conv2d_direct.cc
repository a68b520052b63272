// Direct fp32 convolution on NHWC activations and 16-channel-blocked weights
// (kernels.h). A tile of R output pixels x NV vectors of output channels is
// accumulated in registers: per input value, NV weight vectors are loaded
// once and each pixel's value is broadcast against them. Windows, border rows
// and pixel chunks are conv_window.h's (shared with the f16 conv): one loop
// per kernel row of k * Cin contiguous floats against contiguous weights.
// Tiles: AVX-512 8 x 2 zmm, AVX2 6 x 2 ymm, aarch64 5 x 4 q, x86 baseline
// 2 x 4 xmm (accumulators + weights + one broadcast within the registers).
#include <algorithm>

#include "kernels/fast/conv_window.h"
#include "kernels/fast/simd.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

// acc[r][v] += sum_j w[v][16 j .. +lanes] * x[r][j] over j < n, j in order.
template <typename V, int R, int NV>
__attribute__((always_inline)) inline void Accumulate(int n, const float* const (&w)[NV],
                                                      const float* const (&x)[R], V (&acc)[R][NV]) {
  for (int j = 0; j < n; ++j) {
    V wv[NV];
    for (int v = 0; v < NV; ++v) wv[v] = LoadVec<V>(w[v] + static_cast<size_t>(j) * kConvBlock);
    for (int r = 0; r < R; ++r) {
      const float xr = x[r][j];
      for (int v = 0; v < NV; ++v) acc[r][v] += wv[v] * xr;
    }
  }
}

template <typename V, int R, int NV>
__attribute__((always_inline)) inline void Tile(const ConvShape& s, const float* in,
                                                const float* weight, int p0, int oc0,
                                                const ConvEpilogue& e, float* out) {
  constexpr int kL = kLanes<V>;
  const int k = s.kernel, cin = s.in_channels;
  const TileWindows<float, R> windows(s, in, p0);
  const size_t block_floats = static_cast<size_t>(k) * k * cin * kConvBlock;
  const float* w[NV];
  for (int v = 0; v < NV; ++v) {
    const int o = oc0 + v * kL;
    w[v] = weight + static_cast<size_t>(o / kConvBlock) * block_floats + o % kConvBlock;
  }
  V acc[R][NV];
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NV; ++v) acc[r][v] = V{};
  const int row = k * cin;  // one kernel row of taps x channels: contiguous in NHWC
  alignas(64) float buffer[R][kDirectConvMaxRow];
  for (int ky = 0; ky < k; ++ky) {
    const float* wrow[NV];
    for (int v = 0; v < NV; ++v) wrow[v] = w[v] + static_cast<size_t>(ky) * row * kConvBlock;
    const float* x[R];
    windows.Rows(s, ky, buffer, x);
    Accumulate<V, R, NV>(row, wrow, x, acc);
  }
  for (int r = 0; r < R; ++r) {
    const size_t o = static_cast<size_t>(p0 + r) * s.out_channels + oc0;
    for (int v = 0; v < NV; ++v) {
      V y = acc[r][v];
      if (e.bias) y += LoadVec<V>(e.bias + oc0 + v * kL);
      if (e.residual) y += LoadVec<V>(e.residual + o + v * kL);
      if (e.relu) y = y < 0.f ? V{} : y;
      StoreVec(out + o + v * kL, y);
    }
  }
}

// Pixels [p0, p1) of one channel group as R-pixel tiles, then one shorter
// tile for the rest.
template <typename V, int R, int NV>
__attribute__((always_inline)) inline void Pixels(const ConvShape& s, const float* in,
                                                  const float* weight, int p0, int p1, int oc0,
                                                  const ConvEpilogue& e, float* out) {
  int p = p0;
  for (; p + R <= p1; p += R) Tile<V, R, NV>(s, in, weight, p, oc0, e, out);
  if constexpr (R > 1) {
    if (p < p1) Pixels<V, R - 1, NV>(s, in, weight, p, p1, oc0, e, out);
  }
}

template <typename V, int R, int NV>
__attribute__((always_inline)) inline void Body(const ConvShape& s, const float* in,
                                                const float* weight, const ConvEpilogue& e, int p0,
                                                int p1, int block0, int block1, float* out) {
  constexpr int kGroup = NV * kLanes<V>;  // 16 or 32 channels: whole blocks
  static_assert(kGroup % kConvBlock == 0, "a channel group is whole weight blocks");
  const int oc_end = block1 * kConvBlock;
  for (int c0 = p0; c0 < p1; c0 += kConvChunkPixels) {
    const int c1 = std::min(p1, c0 + kConvChunkPixels);
    int oc = block0 * kConvBlock;
    for (; oc + kGroup <= oc_end; oc += kGroup) Pixels<V, R, NV>(s, in, weight, c0, c1, oc, e, out);
    if constexpr (kGroup > kConvBlock) {  // one block left of a two-block group
      if (oc < oc_end) Pixels<V, R, NV / 2>(s, in, weight, c0, c1, oc, e, out);
    }
  }
}

using ConvFn = void (*)(const ConvShape&, const float*, const float*, const ConvEpilogue&, int, int,
                        int, int, float*);

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f,avx512bw,avx512vl,fma"))) void ConvAvx512(
    const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e, int p0, int p1,
    int block0, int block1, float* out) {
  Body<V16, 8, 2>(s, in, weight, e, p0, p1, block0, block1, out);
}
__attribute__((target("avx2,fma"))) void ConvAvx2(const ConvShape& s, const float* in,
                                                  const float* weight, const ConvEpilogue& e,
                                                  int p0, int p1, int block0, int block1,
                                                  float* out) {
  Body<V8, 6, 2>(s, in, weight, e, p0, p1, block0, block1, out);
}
#endif
void ConvBaseline(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
                  int p0, int p1, int block0, int block1, float* out) {
#if defined(__aarch64__)
  Body<V4, 5, 4>(s, in, weight, e, p0, p1, block0, block1, out);
#else
  Body<V4, 2, 4>(s, in, weight, e, p0, p1, block0, block1, out);
#endif
}

ConvFn SelectConv() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512) return ConvAvx512;
  if (Cpu().avx2_fma) return ConvAvx2;
#endif
  return ConvBaseline;
}

}  // namespace

void Conv2dRange(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
                 int p0, int p1, int block0, int block1, float* out) {
  static const ConvFn impl = SelectConv();
  impl(s, in, weight, e, p0, p1, block0, block1, out);
}

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* out) {
  Conv2dRange(s, in, weight, e, 0, s.out_columns(), 0, s.out_channels / kConvBlock, out);
}

}  // namespace hydra::fast
