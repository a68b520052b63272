// int16 conv of a camera's exact pixels (the stem): the input is the
// preprocessed frame, each value a pixel p in 0..255 times the model's
// image_scale (frames without a resize), so QuantizeU8 at that scale gives
// back p exactly; the weights are int16, one scale per output channel
// (max|w| / 32767). Each output (pixel, channel) is the int32 sum of
// weight * pixel over its window (padding 0), exact: |sum| <= depth * 255 *
// 32767 < 2^31 for depth (k * k * Cin) <= kInt16MaxDepth. Then
// out = float(sum) * (w_scale[c] * x_scale) + bias [+ residual] [ReLU], as
// the int8 convs. So the only error is the weights' rounding to 16 bits
// (2^-16 of each channel's largest weight), and every kernel that sums
// exactly is bitwise the reference.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kernels/conv_shape.h"

namespace hydra {

// The largest k * k * Cin whose int32 sums cannot overflow.
constexpr int kInt16MaxDepth = 257;
// The largest |weight|.
constexpr int kInt16Max = 32767;
// Values the fast kernel may read past the quantized input (the last pair of
// an odd-length kernel row reads one past it, against a zero weight).
constexpr int kInt16InputSlack = 1;

namespace ref {
// `in_q` is the input quantized by QuantizeU8 ([batch][H][W][Cin] int16);
// `weight` canonical, [Cout][Cin][k][k].
void Conv2dInt16(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                 const float* w_scale, float x_scale, const ConvEpilogue& e, float* out);
}  // namespace ref

namespace fast {
// QuantizeU8 into int16, bitwise: AVX2 on x86-64 (where the table has
// conv_int16), the portable loop elsewhere.
void QuantizePixels16(size_t n, const float* x, float scale, int16_t* q);
#if defined(__x86_64__) && defined(__GNUC__)
// ref::Conv2dInt16, bitwise, on PackConvRowPairs weights: a tile of output
// pixels x 16-channel blocks keeps int32 sums in registers, one VPDPWSSD (or
// VPMADDWD + VPADDD) per pixel, block and value pair
// (fast/conv2d_int8_direct.cc). The table's conv_int16: AVX-512 VNNI (zmm,
// 6 x 4 tiles) at avx512vnni and avx512bf16, AVX-512BW at avx512, AVX2 (ymm,
// 6 x 1) at avx2 and avxvnni. `in_q` holds Cin * pixels + kInt16InputSlack
// values. Ranges as in fast::Conv2dRange; any split gives the same output.
void Conv2dInt16Range(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                      const float* w_scale, float x_scale, const ConvEpilogue& e, int p0, int p1,
                      int block0, int block1, float* out);
void Conv2dInt16RangeAvx512(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                            const float* w_scale, float x_scale, const ConvEpilogue& e, int p0,
                            int p1, int block0, int block1, float* out);
void Conv2dInt16RangeAvx2(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                          const float* w_scale, float x_scale, const ConvEpilogue& e, int p0,
                          int p1, int block0, int block1, float* out);
#endif
}  // namespace fast
}  // namespace hydra
