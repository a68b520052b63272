// Direct fp32 convolution on NHWC activations and 16-channel-blocked weights
// (kernels/conv_shape.h, packed at load). A tile of R output pixels x NV vectors of output channels
// is accumulated in registers: per input value, NV weight vectors are loaded once and each pixel's
// value is broadcast against them. Windows, border rows and pixel chunks are conv_window.h's
// (shared with the f16 conv): one loop per kernel row of k * Cin contiguous floats against
// contiguous weights (the stem and other shallow convs); deep 3x3 and 1x1 convs go tap by tap in
// L1-sized depth slices (TapBody). Tiles (pixels x vectors): AVX-512 8 x 2 zmm (rows: 6 x 4, a
// stem tile serves all 64 channels), AVX2 6 x 2 ymm
// (rows: 3 x 4, the weights as FMA memory operands, 4-6% faster on the stem), aarch64 5 x 4 q, x86
// baseline 2 x 4 xmm.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "kernels/conv2d.h"
#include "kernels/fast/conv_window.h"
#include "kernels/fast/simd.h"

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

// out[p0 + r][oc0 ..] = act(acc[r] + bias [+ residual]).
template <typename V, int R, int NV>
__attribute__((always_inline)) inline void Finish(const ConvShape& s, const V (&acc)[R][NV], int p0,
                                                  int oc0, const ConvEpilogue& e, float* out) {
  constexpr int kL = kLanes<V>;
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
  Finish<V, R, NV>(s, acc, p0, oc0, e, out);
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

// Deep convs (Cin >= kTapMinChannels, k <= 3), tap by tap: pixel r's values
// at tap t = (ky, kx) are Cin contiguous floats of the NHWC input, or the
// zero row where the tap is padding, so no window is ever copied. The depth
// (taps x channels, in the order above) is cut into slices whose weights stay
// in L1 while every tile of a pixel chunk runs over them; a tile's sums are
// kept in `partial` between slices (stored and reloaded unchanged), so each
// output is the same chain of multiply-adds as without slices.
constexpr int kTapMinChannels = 16;
constexpr int kMaxTaps = 9;
constexpr int kTapChunkPixels = 256;
constexpr int kSliceWeightBytes = 16 << 10;

struct TapChunk {
  ptrdiff_t offset[kTapChunkPixels];  // window origin (may be padding) from `in`, in floats
  uint16_t valid[kTapChunkPixels];    // bit t: tap t is inside the image
  ptrdiff_t tap_offset[kMaxTaps];     // tap t from the window origin, in floats

  TapChunk(const ConvShape& s, int p0, int p1) {
    const int oh = s.out_height(), ow = s.out_width(), k = s.kernel;
    for (int ky = 0; ky < k; ++ky)
      for (int kx = 0; kx < k; ++kx)
        tap_offset[ky * k + kx] = (static_cast<ptrdiff_t>(ky) * s.in_width + kx) * s.in_channels;
    int b = p0 / (oh * ow), y = p0 / ow % oh, x = p0 % ow;
    for (int p = p0; p < p1; ++p) {
      const int y0 = y * s.stride - s.pad, x0 = x * s.stride - s.pad;
      offset[p - p0] =
          ((static_cast<ptrdiff_t>(b) * s.in_height + y0) * s.in_width + x0) * s.in_channels;
      unsigned bits = 0;
      for (int ky = 0; ky < k; ++ky)
        for (int kx = 0; kx < k; ++kx) {
          const int iy = y0 + ky, ix = x0 + kx;
          if (iy >= 0 && iy < s.in_height && ix >= 0 && ix < s.in_width)
            bits |= 1u << (ky * k + kx);
        }
      valid[p - p0] = static_cast<uint16_t>(bits);
      if (++x == ow) {
        x = 0;
        if (++y == oh) y = 0, ++b;
      }
    }
  }
};

// Tile of R pixels from chunk pixel q over taps [t0, t1) x channels [c0, c1).
template <typename V, int R, int NV>
__attribute__((always_inline)) inline void TapTile(const ConvShape& s, const float* in,
                                                   const TapChunk& chunk, int q,
                                                   const float* const (&w)[NV], int t0, int t1,
                                                   int c0, int c1, bool first, bool last,
                                                   float (*partial)[NV * kLanes<V>], int p, int oc0,
                                                   const ConvEpilogue& e, float* out) {
  constexpr int kL = kLanes<V>;
  const int cin = s.in_channels;
  V acc[R][NV];
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NV; ++v) acc[r][v] = first ? V{} : LoadVec<V>(partial[q + r] + v * kL);
  for (int t = t0; t < t1; ++t) {
    const float* x[R];
    for (int r = 0; r < R; ++r)
      x[r] = (chunk.valid[q + r] >> t & 1 ? in + chunk.offset[q + r] + chunk.tap_offset[t]
                                          : kZeroRow<float>)+c0;
    const float* wt[NV];
    for (int v = 0; v < NV; ++v) wt[v] = w[v] + (static_cast<size_t>(t) * cin + c0) * kConvBlock;
    Accumulate<V, R, NV>(c1 - c0, wt, x, acc);
  }
  if (!last) {
    for (int r = 0; r < R; ++r)
      for (int v = 0; v < NV; ++v) StoreVec(partial[q + r] + v * kL, acc[r][v]);
    return;
  }
  Finish<V, R, NV>(s, acc, p, oc0, e, out);
}

// Chunk pixels [q, q1) as R-pixel tiles, then one shorter tile for the rest.
template <typename V, int R, int NV>
__attribute__((always_inline)) inline void TapPixels(const ConvShape& s, const float* in,
                                                     const TapChunk& chunk, int q, int q1,
                                                     const float* const (&w)[NV], int t0, int t1,
                                                     int c0, int c1, bool first, bool last,
                                                     float (*partial)[NV * kLanes<V>], int p,
                                                     int oc0, const ConvEpilogue& e, float* out) {
  for (; q + R <= q1; q += R, p += R)
    TapTile<V, R, NV>(s, in, chunk, q, w, t0, t1, c0, c1, first, last, partial, p, oc0, e, out);
  if constexpr (R > 1) {
    if (q < q1)
      TapPixels<V, R - 1, NV>(s, in, chunk, q, q1, w, t0, t1, c0, c1, first, last, partial, p, oc0,
                              e, out);
  }
}

template <typename V, int R, int NV>
__attribute__((always_inline)) inline void TapGroup(const ConvShape& s, const float* in,
                                                    const float* weight, const TapChunk& chunk,
                                                    int n, int p0, int oc0, const ConvEpilogue& e,
                                                    float* out) {
  constexpr int kL = kLanes<V>, kGroup = NV * kL;
  const int k = s.kernel, cin = s.in_channels, taps = k * k;
  const size_t block_floats = static_cast<size_t>(taps) * cin * kConvBlock;
  const float* w[NV];
  for (int v = 0; v < NV; ++v) {
    const int o = oc0 + v * kL;
    w[v] = weight + static_cast<size_t>(o / kConvBlock) * block_floats + o % kConvBlock;
  }
  alignas(64) float partial[kTapChunkPixels][kGroup];
  // Depth per slice: its weights (kGroup floats per step) within kSliceWeightBytes.
  const int depth = kSliceWeightBytes / (kGroup * static_cast<int>(sizeof(float)));
  if (cin >= depth) {  // slices within a tap: channel ranges of about `depth`
    const int pieces = (cin + depth - 1) / depth;
    for (int t = 0; t < taps; ++t)
      for (int i = 0; i < pieces; ++i) {
        const int c0 = cin * i / pieces, c1 = cin * (i + 1) / pieces;
        TapPixels<V, R, NV>(s, in, chunk, 0, n, w, t, t + 1, c0, c1, t == 0 && i == 0,
                            t == taps - 1 && i == pieces - 1, partial, p0, oc0, e, out);
      }
    return;
  }
  const int slices = (taps + depth / cin - 1) / (depth / cin);  // whole taps, balanced
  for (int i = 0; i < slices; ++i) {
    const int t0 = taps * i / slices, t1 = taps * (i + 1) / slices;
    TapPixels<V, R, NV>(s, in, chunk, 0, n, w, t0, t1, 0, cin, i == 0, i == slices - 1, partial, p0,
                        oc0, e, out);
  }
}

template <typename V, int R, int NV>
__attribute__((always_inline)) inline void TapBody(const ConvShape& s, const float* in,
                                                   const float* weight, const ConvEpilogue& e,
                                                   int p0, int p1, int block0, int block1,
                                                   float* out) {
  constexpr int kGroup = NV * kLanes<V>;
  const int oc_end = block1 * kConvBlock;
  for (int c0 = p0; c0 < p1; c0 += kTapChunkPixels) {
    const int c1 = std::min(p1, c0 + kTapChunkPixels);
    const TapChunk chunk(s, c0, c1);
    int oc = block0 * kConvBlock;
    for (; oc + kGroup <= oc_end; oc += kGroup)
      TapGroup<V, R, NV>(s, in, weight, chunk, c1 - c0, c0, oc, e, out);
    if constexpr (kGroup > kConvBlock) {
      if (oc < oc_end) TapGroup<V, R, NV / 2>(s, in, weight, chunk, c1 - c0, c0, oc, e, out);
    }
  }
}

// Channels [oc, oc_end) left after the whole groups: halved groups, each
// once, down to one block.
template <typename V, int R, int NV>
__attribute__((always_inline)) inline void RowsTail(const ConvShape& s, const float* in,
                                                    const float* weight, int c0, int c1, int oc,
                                                    int oc_end, const ConvEpilogue& e, float* out) {
  constexpr int kHalf = NV / 2 * kLanes<V>;
  if constexpr (kHalf >= kConvBlock && kHalf % kConvBlock == 0) {
    if (oc + kHalf <= oc_end) {
      Pixels<V, R, NV / 2>(s, in, weight, c0, c1, oc, e, out);
      oc += kHalf;
    }
    RowsTail<V, R, NV / 2>(s, in, weight, c0, c1, oc, oc_end, e, out);
  }
}

// Row by row (any shape with k * Cin <= kDirectConvMaxRow).
template <typename V, int R, int NV>
__attribute__((always_inline)) inline void RowsBody(const ConvShape& s, const float* in,
                                                    const float* weight, const ConvEpilogue& e,
                                                    int p0, int p1, int block0, int block1,
                                                    float* out) {
  constexpr int kGroup = NV * kLanes<V>;  // 32 or 64 channels: whole blocks
  static_assert(kGroup % kConvBlock == 0, "a channel group is whole weight blocks");
  const int oc_end = block1 * kConvBlock;
  for (int c0 = p0; c0 < p1; c0 += kConvChunkPixels) {
    const int c1 = std::min(p1, c0 + kConvChunkPixels);
    int oc = block0 * kConvBlock;
    for (; oc + kGroup <= oc_end; oc += kGroup) Pixels<V, R, NV>(s, in, weight, c0, c1, oc, e, out);
    RowsTail<V, R, NV>(s, in, weight, c0, c1, oc, oc_end, e, out);
  }
}

// One ISA's two loops, each its own function (inlined into one, GCC
// spilled the tiles' accumulators), with tiles R x NV (taps), RR x RNV (rows).
struct ConvLoops {
  ConvRangeFn taps, rows;
};

#define HYDRA_CONV_LOOPS(name, attr, V, R, NV, RR, RNV)                                            \
  attr void name##Taps(const ConvShape& s, const float* in, const float* w, const ConvEpilogue& e, \
                       int p0, int p1, int b0, int b1, float* out) {                               \
    TapBody<V, R, NV>(s, in, w, e, p0, p1, b0, b1, out);                                           \
  }                                                                                                \
  attr void name##Rows(const ConvShape& s, const float* in, const float* w, const ConvEpilogue& e, \
                       int p0, int p1, int b0, int b1, float* out) {                               \
    RowsBody<V, RR, RNV>(s, in, w, e, p0, p1, b0, b1, out);                                        \
  }                                                                                                \
  constexpr ConvLoops name{name##Taps, name##Rows};

#if defined(__x86_64__) && defined(__GNUC__)
HYDRA_CONV_LOOPS(kAvx512, __attribute__((target("avx512f,avx512bw,avx512vl,fma"))), V16, 8, 2, 6, 4)
HYDRA_CONV_LOOPS(kAvx2, __attribute__((target("avx2,fma"))), V8, 6, 2, 3, 4)
#endif
#if defined(__aarch64__)
HYDRA_CONV_LOOPS(kBaseline, , V4, 5, 4, 5, 4)
#else
HYDRA_CONV_LOOPS(kBaseline, , V4, 2, 4, 2, 4)
#endif
#undef HYDRA_CONV_LOOPS

}  // namespace

void Conv2dRange(const KernelTable& k, const ConvShape& s, const float* in, const float* weight,
                 const ConvEpilogue& e, int p0, int p1, int block0, int block1, float* out) {
  const ConvRangeFn impl = s.in_channels >= kTapMinChannels && s.kernel * s.kernel <= kMaxTaps
                               ? k.conv_taps
                               : k.conv_rows;
  impl(s, in, weight, e, p0, p1, block0, block1, out);
}

void Conv2d(const KernelTable& k, const ConvShape& s, const float* in, const float* weight,
            const ConvEpilogue& e, float* out) {
  Conv2dRange(k, s, in, weight, e, 0, s.out_columns(), 0, s.out_channels / kConvBlock, out);
}

}  // namespace hydra::fast

namespace hydra {

void InitConvDirect(CpuLevel level, KernelTable* t) {
  const fast::ConvLoops* loops = &fast::kBaseline;
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx512(level))
    loops = &fast::kAvx512;
  else if (HasAvx2(level))
    loops = &fast::kAvx2;
#endif
  t->conv_taps = loops->taps;
  t->conv_rows = loops->rows;
  t->conv_isa = fast::IsaVariantName(level);
}

}  // namespace hydra
