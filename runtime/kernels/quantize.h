// Per-tensor dynamic activation quantization shared by the reference and the
// fast int8 paths (one implementation, so both see the same integers).
#pragma once

#include <cstddef>
#include <cstdint>

namespace hydra {

// max(0, x[0], ..., x[n-1]).
float MaxOf(size_t n, const float* x);
// Scale of a non-negative tensor as uint8: max(x) / 255 (1 when max <= 0).
float U8Scale(size_t n, const float* x);
// The same from a MaxOf (so partial maxima can be combined first).
inline float U8ScaleOfMax(float max) { return max > 0.f ? max / 255.f : 1.f; }
// q = clamp(round(x / scale), 0, 255) (half up): x * (1 / scale), clamped
// (negative values and NaN to 0), plus 0.5, truncated.
void QuantizeU8(size_t n, const float* x, float scale, uint8_t* q);
// The same into int16 (the int16 conv's pixels, kernels/conv2d_int16.h).
void QuantizeU8(size_t n, const float* x, float scale, int16_t* q);
// Scale of a tensor as symmetric int8: max|x| / 127 (1 when all zero).
float S8Scale(size_t n, const float* x);
// q = clamp(round(x / scale), -127, 127).
void QuantizeS8(size_t n, const float* x, float scale, int8_t* q);
// The same values plus 128, as uint8 (the unsigned operand of VNNI).
void QuantizeS8Biased(size_t n, const float* x, float scale, uint8_t* q);

}  // namespace hydra
