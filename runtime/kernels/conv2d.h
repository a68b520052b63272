// f32 convs: the reference (canonical OIHW weights, kernels/packing/
// weight_packing.h), the direct conv and Winograd F(2x2, 3x3) (packed
// weights). Tests hold the fast ones to the reference on odd shapes.
#pragma once

#include <cstddef>

#include "kernels/conv_shape.h"
#include "kernels/kernel_table.h"

namespace hydra {

namespace ref {
// `weight` canonical, [Cout][Cin][k][k].
void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* out);
}  // namespace ref

namespace fast {

// Direct conv (no im2col): tiles of output pixels x output-channel vectors
// accumulated in registers over the taps and input channels, on the
// table's vector width. `weight` blocked (PackConvBlocked). Output pixels
// [p0, p1) (over batch x OH x OW) x channel blocks [block0, block1) of 16;
// every output element is the same dot product (taps in (ky, kx) order,
// channels innermost) whatever the ranges, so any split gives bitwise the
// same output. k * Cin <= 1536 (a 3x3 conv over 512 channels).
constexpr int kDirectConvMaxRow = 3 * 512;
void Conv2dRange(const KernelTable& k, const ConvShape& s, const float* in, const float* weight,
                 const ConvEpilogue& e, int p0, int p1, int block0, int block1, float* out);
// The whole conv on one thread.
void Conv2d(const KernelTable& k, const ConvShape& s, const float* in, const float* weight,
            const ConvEpilogue& e, float* out);

// Winograd F(2x2, 3x3) for 3x3 / 1 / pad 1 fp32 convs: each 2x2 output tile
// from its 4x4 input tile, 16 multiply-adds per tile and channel pair instead
// of 36. Not bitwise Conv2d: the transforms round differently (tests bound
// it against ref::Conv2d). Tiles run over batch x ceil(OH/2) x ceil(OW/2).
// WinogradSuits: Cin a multiple of 16 (whole vectors), the transformed weights at most
// kWinogradMaxWeightPairs (Cin x Cout) pairs (layer4's 512 x 512 would add 12 MB per conv), and at
// most 25% of the tiles' outputs past the map's edge.
constexpr long long kWinogradMaxWeightPairs = 256 * 256;
constexpr int kWinogradChunkTiles = 42;  // tiles transformed and multiplied per pass
bool WinogradSuits(const ConvShape& s);
int WinogradTiles(const ConvShape& s);
// The packed (transformed) weights: per transform position xi (16), a 1x1
// conv weight in the blocked layout, [16][Cout / 16][Cin][16]; from the
// canonical 3x3 weight, computed in double.
size_t WinogradWeightFloats(const ConvShape& s);
void WinogradWeights(const ConvShape& s, const float* oihw, float* u);
// One worker's scratch (the transformed input and products of one chunk).
size_t WinogradScratchFloats(const ConvShape& s);
// Tiles [tile0, tile1) x output channel blocks [block0, block1); every output
// is computed the same way whatever the ranges, so any split is bitwise the
// whole.
void Conv2dWinogradRange(const KernelTable& k, const ConvShape& s, const float* in, const float* u,
                         const ConvEpilogue& e, int tile0, int tile1, int block0, int block1,
                         float* scratch, float* out);

}  // namespace fast
}  // namespace hydra
