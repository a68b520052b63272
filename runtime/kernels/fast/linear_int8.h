// The variants of the kernel table's linear_int8 (kernels/kernel_table.h),
// one per file, and the dequantizing step they share. Each is held to
// ref::LinearInt8 by the tests, at every level the CPU runs.
#pragma once

#include <cstdint>

namespace hydra::fast {

void LinearInt8RowsPortable(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                            const int32_t* row_sums, const uint8_t* x_u8, int zero_point,
                            float x_scale, const float* b, float* y);
#if defined(__x86_64__) && defined(__GNUC__)
// AVX-512 VNNI (vpdpbusd), four rows per pass.
void LinearInt8RowsVnni(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                        const int32_t* row_sums, const uint8_t* x_u8, int zero_point, float x_scale,
                        const float* b, float* y);
// AVX2 + FMA (vpmaddwd on int16-widened operands, exact), four rows per pass.
void LinearInt8RowsAvx2(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                        const int32_t* row_sums, const uint8_t* x_u8, int zero_point, float x_scale,
                        const float* b, float* y);
#endif
#if defined(__aarch64__)
// SDOT (dotprod), four rows per pass; only on CPUs with the dotprod level.
void LinearInt8RowsDot(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                       const int32_t* row_sums, const uint8_t* x_u8, int zero_point, float x_scale,
                       const float* b, float* y);
#endif

// y[i] from the dot product of row i with x_u8 (which carries zero_point).
inline float FinishLinearInt8(int i, int32_t dot_biased, const float* w_scale,
                              const int32_t* row_sums, int zero_point, float x_scale,
                              const float* b) {
  const int32_t dot = dot_biased - zero_point * row_sums[i];
  return static_cast<float>(dot) * (w_scale[i] * x_scale) + (b ? b[i] : 0.f);
}

}  // namespace hydra::fast
