// The walk over output pixels and 16-channel blocks that the bf16 and int8
// direct convs share: chunks of kConvChunkPixels pixels; in each, blocks
// Conv::kWideTileBlocks at a time in Conv::kWideTilePixels-pixel tiles, then
// (wide tiles of more than two blocks) two and one in 12-pixel tiles. A conv
// is a type with
//   template <int R, int NB> void Tile(int p, int block) const;  // its ISA's target
//   template <int R, int NB> static void Blocks(const Conv&, int p0, int p1, int block);
// where Blocks runs TilePixels<Conv, R, NB> in a function of the conv's
// target, flattened and not inlined: each tile shape its own function
// (inlined into one, the tiles' accumulators spill).
#pragma once

#include <algorithm>
#include <cstdint>

#include "kernels/fast/conv_window.h"

namespace hydra::fast {

// The operands of one direct conv range, the base of each ISA's conv type:
// bf16 (the input and weights bf16 bits) and the integer convs (the
// quantized input, its scale and the weights' per channel): int8 (the
// pixel-major uint8 input; `s` counts the padded channels) and int16.
struct Bf16ConvOperands {
  const ConvShape& s;
  const uint16_t* in;
  const uint16_t* weight;
  const ConvEpilogue& e;
  float* out;
};
template <typename In, typename Weight>
struct IntConvOperands {
  const ConvShape& s;
  const In* in;
  const Weight* weight;
  const float* w_scale;
  float x_scale;
  const ConvEpilogue& e;
  float* out;
};
using Int8ConvOperands = IntConvOperands<uint8_t, int8_t>;

// The default wide tile: 6 pixels x 4 blocks (24 zmm accumulators, 4 weight
// vectors and a broadcast).
constexpr int kWideTilePixels = 6, kWideTileBlocks = 4, kNarrowTilePixels = 12;

// Pixels [p0, p1) of blocks [block, block + NB) as R-pixel tiles, then one
// shorter tile for the rest.
template <typename Conv, int R, int NB>
inline void TilePixels(const Conv& conv, int p0, int p1, int block) {
  int p = p0;
  for (; p + R <= p1; p += R) conv.template Tile<R, NB>(p, block);
  if constexpr (R > 1) {
    if (p < p1) TilePixels<Conv, R - 1, NB>(conv, p, p1, block);
  }
}

// Pixels [p0, p1) x blocks [block0, block1).
template <typename Conv>
inline void WalkTiles(const Conv& conv, int p0, int p1, int block0, int block1) {
  for (int c0 = p0; c0 < p1; c0 += kConvChunkPixels) {
    const int c1 = std::min(p1, c0 + kConvChunkPixels);
    int b = block0;
    for (; b + Conv::kWideTileBlocks <= block1; b += Conv::kWideTileBlocks)
      Conv::template Blocks<Conv::kWideTilePixels, Conv::kWideTileBlocks>(conv, c0, c1, b);
    if constexpr (Conv::kWideTileBlocks > 2) {
      for (; b + 2 <= block1; b += 2) Conv::template Blocks<kNarrowTilePixels, 2>(conv, c0, c1, b);
    }
    if constexpr (Conv::kWideTileBlocks > 1) {
      if (b < block1) Conv::template Blocks<kNarrowTilePixels, 1>(conv, c0, c1, b);
    }
  }
}

}  // namespace hydra::fast
