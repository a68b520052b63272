// Direct fp32 convolution on NHWC activations and 16-channel-blocked weights
// (kernels.h). A tile of R output pixels x NV vectors of output channels is
// accumulated in registers: per input value, NV weight vectors are loaded
// once and each pixel's value is broadcast against them. Each pixel reads
// its own input window, so a tile may span rows and images (short rows fill
// whole tiles). A kernel row is k * Cin contiguous floats (NHWC) against
// contiguous weights: one loop per row; a row in the padding reads zeros,
// and one that crosses the left or right border is copied with its padding
// taps zeroed first. Either way every output is the same products in the
// same order. Pixels are taken in chunks so a chunk's inputs stay in cache
// across the channel blocks, and a channel group's kernel rows in passes of
// at most kPassBytes of weights, so the weights the chunk's tiles share stay
// in L2 (a layer4 group's 3 x 3 x 512 taps are 590 KB); between passes the
// tile's sums wait in the output, as floats, so the order of every sum is
// the same whatever the passes.
// Tiles: AVX-512 8 x 2 zmm, AVX2 6 x 2 ymm, aarch64 5 x 4 q, x86 baseline
// 2 x 4 xmm (accumulators + weights + one broadcast within the registers).
#include <algorithm>

#include "kernels/fast/simd.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

constexpr int kChunkPixels = 96;
constexpr size_t kPassBytes = 128 * 1024;
alignas(64) const float kZeros[kDirectConvMaxRow] = {};

// Kernel row iy of the window starting at column x0 of `image`: k * Cin
// floats, read in place when inside the image, zeros above or below it, and
// copied into `buffer` with the padding taps zeroed when it crosses the left
// or right border.
inline const float* KernelRow(const ConvShape& s, const float* image, int iy, int x0,
                              float* buffer) {
  const int k = s.kernel, cin = s.in_channels;
  if (iy < 0 || iy >= s.in_height) return kZeros;
  const float* line = image + static_cast<size_t>(iy) * s.in_width * cin;
  if (x0 >= 0 && x0 + k <= s.in_width) return line + static_cast<size_t>(x0) * cin;
  for (int kx = 0; kx < k; ++kx) {
    const int ix = x0 + kx;
    const float* src = ix >= 0 && ix < s.in_width ? line + static_cast<size_t>(ix) * cin : kZeros;
    for (int c = 0; c < cin; ++c) buffer[kx * cin + c] = src[c];
  }
  return buffer;
}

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

// Kernel rows [ky0, ky1) of a tile: sums start at zero (ky0 == 0) or from
// the output, and get the epilogue after the last row (ky1 == k).
struct RowPass {
  int ky0, ky1;
};

template <typename V, int R, int NV>
__attribute__((always_inline)) inline void Tile(const ConvShape& s, const float* in,
                                                const float* weight, int p0, int oc0, RowPass pass,
                                                const ConvEpilogue& e, float* out) {
  constexpr int kL = kLanes<V>;
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel, cin = s.in_channels;
  const float* image[R];
  int y0[R], x0[R];
  for (int r = 0; r < R; ++r) {
    const int p = p0 + r;
    image[r] = in + static_cast<size_t>(p / (oh * ow)) * s.in_height * s.in_width * cin;
    y0[r] = p / ow % oh * s.stride - s.pad;
    x0[r] = p % ow * s.stride - s.pad;
  }
  const size_t block_floats = static_cast<size_t>(k) * k * cin * kConvBlock;
  const float* w[NV];
  for (int v = 0; v < NV; ++v) {
    const int o = oc0 + v * kL;
    w[v] = weight + static_cast<size_t>(o / kConvBlock) * block_floats + o % kConvBlock;
  }
  V acc[R][NV];
  for (int r = 0; r < R; ++r) {
    const float* partial = out + static_cast<size_t>(p0 + r) * s.out_channels + oc0;
    for (int v = 0; v < NV; ++v) acc[r][v] = pass.ky0 == 0 ? V{} : LoadVec<V>(partial + v * kL);
  }
  const int row = k * cin;  // one kernel row of taps x channels: contiguous in NHWC
  const float* wrow[NV];
  // The tile's pixels in one output row, every window inside the image's
  // columns: pixel r's kernel row is the first one's plus r * stride * Cin.
  const bool one_row = p0 / ow == (p0 + R - 1) / ow && x0[0] >= 0 && x0[R - 1] + k <= s.in_width;
  if (one_row) {
    const size_t step = static_cast<size_t>(s.stride) * cin;
    for (int ky = pass.ky0; ky < pass.ky1; ++ky) {
      for (int v = 0; v < NV; ++v) wrow[v] = w[v] + static_cast<size_t>(ky) * row * kConvBlock;
      const int iy = y0[0] + ky;
      const float* x[R];
      if (iy < 0 || iy >= s.in_height) {
        for (int r = 0; r < R; ++r) x[r] = kZeros;
      } else {
        const float* base = image[0] + (static_cast<size_t>(iy) * s.in_width + x0[0]) * cin;
        for (int r = 0; r < R; ++r) x[r] = base + r * step;
      }
      Accumulate<V, R, NV>(row, wrow, x, acc);
    }
  } else {
    alignas(64) float buffer[R][kDirectConvMaxRow];
    for (int ky = pass.ky0; ky < pass.ky1; ++ky) {
      for (int v = 0; v < NV; ++v) wrow[v] = w[v] + static_cast<size_t>(ky) * row * kConvBlock;
      const float* x[R];
      for (int r = 0; r < R; ++r) x[r] = KernelRow(s, image[r], y0[r] + ky, x0[r], buffer[r]);
      Accumulate<V, R, NV>(row, wrow, x, acc);
    }
  }
  const bool last = pass.ky1 == k;
  for (int r = 0; r < R; ++r) {
    const size_t o = static_cast<size_t>(p0 + r) * s.out_channels + oc0;
    for (int v = 0; v < NV; ++v) {
      V y = acc[r][v];
      if (!last) {
        StoreVec(out + o + v * kL, y);
        continue;
      }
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
                                                  RowPass pass, const ConvEpilogue& e, float* out) {
  int p = p0;
  for (; p + R <= p1; p += R) Tile<V, R, NV>(s, in, weight, p, oc0, pass, e, out);
  if constexpr (R > 1) {
    if (p < p1) Pixels<V, R - 1, NV>(s, in, weight, p, p1, oc0, pass, e, out);
  }
}

// Each pass over the kernel rows of one channel group, in order.
template <typename V, int R, int NV>
__attribute__((always_inline)) inline void Passes(const ConvShape& s, const float* in,
                                                  const float* weight, int p0, int p1, int oc0,
                                                  const ConvEpilogue& e, float* out) {
  const size_t row_bytes = sizeof(float) * s.kernel * s.in_channels * NV * kLanes<V>;
  const int rows = static_cast<int>(std::max<size_t>(1, kPassBytes / row_bytes));
  for (int ky0 = 0; ky0 < s.kernel; ky0 += rows)
    Pixels<V, R, NV>(s, in, weight, p0, p1, oc0, RowPass{ky0, std::min(s.kernel, ky0 + rows)}, e,
                     out);
}

template <typename V, int R, int NV>
__attribute__((always_inline)) inline void Body(const ConvShape& s, const float* in,
                                                const float* weight, const ConvEpilogue& e, int p0,
                                                int p1, int block0, int block1, float* out) {
  constexpr int kGroup = NV * kLanes<V>;  // 16 or 32 channels: whole blocks
  static_assert(kGroup % kConvBlock == 0, "a channel group is whole weight blocks");
  const int oc_end = block1 * kConvBlock;
  for (int c0 = p0; c0 < p1; c0 += kChunkPixels) {
    const int c1 = std::min(p1, c0 + kChunkPixels);
    int oc = block0 * kConvBlock;
    for (; oc + kGroup <= oc_end; oc += kGroup) Passes<V, R, NV>(s, in, weight, c0, c1, oc, e, out);
    if constexpr (kGroup > kConvBlock) {  // one block left of a two-block group
      if (oc < oc_end) Passes<V, R, NV / 2>(s, in, weight, c0, c1, oc, e, out);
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
