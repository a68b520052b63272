// Matrix-vector products y = W x + b, W [n][k] row-major (the blob's
// canonical layout: no packing), in f32, f16 (IEEE half weights, f32
// everything else) and int8 (per-row scale `w_scale`; x quantized per
// tensor at run time, kernels/quantize.h).
#pragma once

#include <cstdint>

#include "kernels/kernel_table.h"

namespace hydra {

namespace ref {
// b may be nullptr.
void Linear(int n, int k, const float* w, const float* b, const float* x, float* y);
void LinearF16(int n, int k, const uint16_t* w, const float* b, const float* x, float* y);
// `unsigned_input`: x >= 0 (it follows a ReLU), quantized as uint8; else as
// symmetric int8.
void LinearInt8(int n, int k, const int8_t* w, const float* w_scale, const float* b, const float* x,
                bool unsigned_input, float* y);
}  // namespace ref

// The fast ones are the kernel table's linear_f32 / linear_f16 / linear_int8
// over rows [row0, row1); a row0 that is a multiple of 4 keeps every split
// bitwise the whole. linear_int8 takes x_u8 = quantized x + zero_point (128
// for signed int8 activations, 0 for uint8 ones) and row_sums[i] = the sum of
// row i of w: y = (w . x_u8 - zero_point * row_sums) * w_scale * x_scale + b.

}  // namespace hydra
