// The variants of the kernel table's gemm_u8s8, one per file, the other
// int8 conv members' variant pickers, and the float epilogue the GEMMs share.
// Each is held to ref::Conv2dInt8 by the tests at every level the CPU runs.
#pragma once

#include <cstdint>

#include "kernels/conv2d_int8.h"
#include "kernels/kernel_table.h"

namespace hydra::fast {

constexpr int kU8Panel = 32;  // columns per packed panel (kernels.h layout)

void GemmU8S8Portable(int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a,
                      const uint8_t* b_packed, const float* w_scale, float x_scale,
                      const ConvEpilogue& e, float* c);
#if defined(__x86_64__) && defined(__GNUC__)
// AVX-512 VNNI (vpdpbusd).
void GemmU8S8Vnni(int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a,
                  const uint8_t* b_packed, const float* w_scale, float x_scale,
                  const ConvEpilogue& e, float* c);
// AVX2 + FMA (vpmaddwd on int16-widened operands, exact).
void GemmU8S8Avx2(int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a,
                  const uint8_t* b_packed, const float* w_scale, float x_scale,
                  const ConvEpilogue& e, float* c);
#endif
#if defined(__aarch64__)
// SDOT (dotprod); only on CPUs with the dotprod level.
void GemmU8S8Dot(int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a,
                 const uint8_t* b_packed, const float* w_scale, float x_scale,
                 const ConvEpilogue& e, float* c);
#endif

Im2colU8Fn Im2colU8For(CpuLevel level);
QuantizePixelsFn QuantizePixelsFor(CpuLevel level);

// out[row, col + j] for j < cols from the int32 sums acc[j]: scale, bias,
// residual, ReLU.
inline void FinishU8S8Row(int row, int col, int cols, int n, const int32_t* acc,
                          const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  const float scale = w_scale[row] * x_scale;
  const float bias = e.bias ? e.bias[row] : 0.f;
  const size_t base = static_cast<size_t>(row) * n + col;
  for (int j = 0; j < cols; ++j) {
    float v = static_cast<float>(acc[j]) * scale + bias;
    if (e.residual) v += e.residual[base + j];
    c[base + j] = (e.relu && v < 0.f) ? 0.f : v;
  }
}

}  // namespace hydra::fast
