// The variants behind fast::GemmU8S8Panels (kernels.h), one per file, and the
// float epilogue they share. Each is held to ref::Conv2dInt8 by the tests
// (HYDRA_CPU picks which one runs).
#pragma once

#include <cstdint>

#include "kernels/kernels.h"

namespace hydra::fast {

constexpr int kU8Panel = 32;  // columns per packed panel (kernels.h layout)

using GemmU8S8Fn = void (*)(int row0, int row1, int panel0, int panel1, int n, int k,
                            const int8_t* a, const uint8_t* b_packed, const float* w_scale,
                            float x_scale, const ConvEpilogue& e, float* c);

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
// SDOT (dotprod); call only when Cpu().dotprod.
void GemmU8S8Dot(int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a,
                 const uint8_t* b_packed, const float* w_scale, float x_scale,
                 const ConvEpilogue& e, float* c);
#endif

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
