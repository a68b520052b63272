// bf16 compute conv (one definition in two arithmetics; the reference
// emulates both, each native kernel is held bitwise to its own):
//  - the weights are bf16 (canonical OIHW for the reference; for the native
//    kernels row pairs, PackConvRowPairs, or for BFMMLA row quads,
//    PackConvRowQuads, packed at load);
//  - the input map is rounded to bf16 first (RoundToBf16, ties to even);
//  - each output (pixel, channel) starts from +0 and, per kernel row ky in
//    order, takes the k * Cin contiguous NHWC values of that row (padding taps
//    0; one zero value with a zero weight appended when k * Cin is odd) in
//    pairs (v[2j], v[2j + 1]), j in order, each pair one lane step of the
//    CPU's bf16 dot product against its weights:
//      Bf16Dot::kVdpbf16ps, x86 AVX512_BF16 and the portable default:
//        DotBf16Pair (kernels/bfloat16.h: the odd element's product first,
//        one fp32 FMA rounding each, denormals read as zero, tiny results
//        flushed);
//      Bf16Dot::kBfdot, aarch64 BF16 (BFDOT): BfdotPair
//        (kernels/bfloat16_arm.h: both products and their sum rounded, then
//        added, each rounding to odd; denormals flushed);
//  - then + bias [+ residual] [ReLU] in f32; the output is f32 NHWC.
// bf16 keeps f32's exponent range, so no input overflows; each product is
// exact and the sums are f32, so the error is the inputs' and weights'
// rounding (2^-8 relative each) plus f32 accumulation (2^-23 a step under
// round-to-odd).
#pragma once

#include <cstddef>
#include <cstdint>

#include "kernels/conv_shape.h"

namespace hydra {

enum class Bf16Dot { kVdpbf16ps, kBfdot };

namespace ref {
void RoundToBf16(size_t n, const float* in, uint16_t* out);
// `in` is the input already rounded to bf16 ([batch][H][W][Cin]); `weight`
// canonical, [Cout][Cin][k][k] bf16.
void Conv2dBf16(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
                const ConvEpilogue& e, float* out, Bf16Dot dot = Bf16Dot::kVdpbf16ps);
}  // namespace ref

namespace fast {
// ref::RoundToBf16, bitwise, vectorized for AVX-512 on x86-64 (the
// conv_bf16 kernel's CPUs); the reference elsewhere.
void RoundToBf16(size_t n, const float* in, uint16_t* out);
// ref::Conv2dBf16 with VDPBF16PS (the kernel table's conv_bf16 at the
// avx512bf16 level), bitwise, on PackConvRowPairs weights: a tile of output
// pixels x 16-channel blocks (6 x 4, else 12 x 2 or 12 x 1) accumulates in
// registers, one instruction per pixel, block and value pair. Ranges as in fast::Conv2dRange; any
// split gives bitwise the same output. x86-64 only.
void Conv2dBf16Range(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
                     const ConvEpilogue& e, int p0, int p1, int block0, int block1, float* out);
// ref::Conv2dBf16 with Bf16Dot::kBfdot, bitwise, with aarch64 BFMMLA (the
// table's conv_bf16 at the armv86 level), on PackConvRowQuads weights: a tile
// of 4 output pixels x one 16-channel block keeps 16 2 x 2 accumulators; per
// 4 values of a row, one pixel-pair vector per 2 pixels and one weight vector
// per channel pair (a row's last lone pair: BFDOT). Ranges as in
// Conv2dBf16Range. aarch64 only.
void Conv2dBf16MmlaRange(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
                         const ConvEpilogue& e, int p0, int p1, int block0, int block1, float* out);
}  // namespace fast

}  // namespace hydra
