// The tile of aarch64's direct convs on 2 x 2 matrix multiply-accumulates
// (USMMLA: uint8 x int8, 8 values a row; BFMMLA: bf16, 4 values). One
// instruction multiplies two pixels' next 8 row bytes (a 2 x g matrix) by
// two channels' weights for those values (g x 2; PackRowGroups with g values
// in 8 bytes) into a 2 x 2 block, lanes (pixel 2p, 2p + 1) x (channel 2q,
// 2q + 1). A tile of R <= 4 output pixels x one 16-channel block keeps
// (R + 1) / 2 x 8 accumulators; per group of a kernel row, 8 weight vectors
// and a vector per pixel pair. An odd tile's last pair repeats its pixel (the
// copy's sums are dropped). Windows and border rows are conv_window.h's, the
// walk direct_tiles.h's.
//
// A conv is an Op with
//   using T (row values), W (weights), Acc (the 2 x 2 block's vector);
//   static constexpr int kGroup;                    // values in 8 bytes
//   static Acc Mac(Acc, uint8x16_t x, uint8x16_t w);  // the instruction
//   template <int R, int P> void Tail(int n, const W*, const T* const (&)[R],
//                                     int at, Acc (&)[P][kChannelPairs]) const;
//   void Finish(Acc sums, size_t out_offset, int channel) const;  // 4 channels
// where Tail takes a row's last n < kGroup values (PartialGroup does it with
// zeros after them). Include it after the instruction's target pragma: its
// functions take the including file's target.
#pragma once

#include <arm_neon.h>

#include <cstring>

#include "kernels/fast/direct_tiles.h"

namespace hydra::fast::mmla {

constexpr int kChannelPairs = kConvBlock / 2;
constexpr int kGroupBytes = 8 * kConvBlock;  // one group's weights for a block

// Bytes [0, 8) at a and at b.
inline uint8x16_t PixelPair(const void* a, const void* b) {
  return vcombine_u8(vld1_u8(static_cast<const uint8_t*>(a)),
                     vld1_u8(static_cast<const uint8_t*>(b)));
}

// Pixel pair p of R: the last pair of an odd tile repeats its pixel.
template <int R, typename T>
inline const T* Second(const T* const (&x)[R], int p) {
  return x[2 * p + 1 < R ? 2 * p + 1 : 2 * p];
}

// One group of each pixel pair's values against its 8 channel pairs' weights.
template <class Op, int R, int P>
inline void Group(const typename Op::W* w, const uint8x16_t (&xv)[P],
                  typename Op::Acc (&acc)[P][kChannelPairs]) {
  uint8x16_t wv[kChannelPairs];
  for (int q = 0; q < kChannelPairs; ++q)
    wv[q] = vld1q_u8(reinterpret_cast<const uint8_t*>(w) + 16 * q);
  for (int p = 0; p < P; ++p)
    for (int q = 0; q < kChannelPairs; ++q) acc[p][q] = Op::Mac(acc[p][q], xv[p], wv[q]);
}

// The row's last n < kGroup values from `at`, zeros after them (whose packed
// weights are zero: PackRowGroups zero-fills past the row).
template <class Op, int R, int P>
inline void PartialGroup(int n, const typename Op::W* w, const typename Op::T* const (&x)[R],
                         int at, typename Op::Acc (&acc)[P][kChannelPairs]) {
  using T = typename Op::T;
  uint8x16_t xv[P];
  for (int p = 0; p < P; ++p) {
    T a[Op::kGroup] = {}, b[Op::kGroup] = {};
    std::memcpy(a, x[2 * p] + at, n * sizeof(T));
    std::memcpy(b, Second(x, p) + at, n * sizeof(T));
    xv[p] = PixelPair(a, b);
  }
  Group<Op, R>(w, xv, acc);
}

// Pixel r's sums of channels c .. c + 3 (c even: pairs c / 2 and c / 2 + 1).
template <typename Acc>
inline Acc PixelSums(const Acc& lo, const Acc& hi, int r) {
  using Lanes = int32_t __attribute__((vector_size(16)));
  return r % 2 == 0 ? __builtin_shuffle(lo, hi, Lanes{0, 1, 4, 5})
                    : __builtin_shuffle(lo, hi, Lanes{2, 3, 6, 7});
}

// Output pixels [p0, p0 + R) of 16-channel block `block`.
template <class Op, int R>
inline void Tile(const Op& op, int p0, int block) {
  using T = typename Op::T;
  using W = typename Op::W;
  constexpr int P = (R + 1) / 2;
  const ConvShape& s = op.s;
  const int k = s.kernel, row = k * s.in_channels, groups = (row + Op::kGroup - 1) / Op::kGroup;
  constexpr int kGroupWeights = kGroupBytes / sizeof(W);
  const TileWindows<T, R> windows(s, op.in, p0);
  const W* w = op.weight + static_cast<size_t>(block) * k * groups * kGroupWeights;
  typename Op::Acc acc[P][kChannelPairs];
  for (int p = 0; p < P; ++p)
    for (int q = 0; q < kChannelPairs; ++q) acc[p][q] = typename Op::Acc{};
  alignas(64) T buffer[R][kDirectConvMaxRow];
  for (int ky = 0; ky < k; ++ky) {
    const T* x[R];
    windows.Rows(s, ky, buffer, x);
    const W* wrow = w + static_cast<size_t>(ky) * groups * kGroupWeights;
    int j = 0;
    for (; j < row / Op::kGroup; ++j) {
      uint8x16_t xv[P];
      const int at = j * Op::kGroup;
      for (int p = 0; p < P; ++p) xv[p] = PixelPair(x[2 * p] + at, Second(x, p) + at);
      Group<Op, R>(wrow + static_cast<size_t>(j) * kGroupWeights, xv, acc);
    }
    if (j < groups)
      op.template Tail<R>(row - j * Op::kGroup, wrow + static_cast<size_t>(j) * kGroupWeights, x,
                          j * Op::kGroup, acc);
  }
  const int oc = block * kConvBlock;
  for (int r = 0; r < R; ++r) {
    const size_t o = static_cast<size_t>(p0 + r) * s.out_channels + oc;
    for (int c = 0; c < kConvBlock; c += 4)
      op.Finish(PixelSums(acc[r / 2][c / 2], acc[r / 2][c / 2 + 1], r), o + c, oc + c);
  }
}

// The conv type WalkTiles takes: 4-pixel tiles of one block.
template <class Op>
struct Conv : Op {
  static constexpr int kWideTilePixels = 4, kWideTileBlocks = 1;

  template <int R, int NB>
  void Tile(int p0, int block) const {
    static_assert(NB == 1, "one block per tile");
    mmla::Tile<Op, R>(*this, p0, block);
  }

  template <int R, int NB>
  __attribute__((flatten, noinline)) static void Blocks(const Conv& c, int p0, int p1, int block) {
    TilePixels<Conv, R, NB>(c, p0, p1, block);
  }
};

}  // namespace hydra::fast::mmla
