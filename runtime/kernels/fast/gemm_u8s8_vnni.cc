// uint8 x int8 GEMM with AVX-512 VNNI: 8-row x 32-column tiles of vpdpbusd,
// the float epilogue done in vector registers.
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <algorithm>

#include "kernels/fast/gemm_u8s8.h"
#include "kernels/fast/vnni_dot.h"

namespace hydra::fast {
namespace {

constexpr int kMr = 8;

template <int MR, int NV>
__attribute__((target("avx512f,avx512bw,avx512vnni"), always_inline)) inline void VnniTile(
    int i, int kq, int k, const int8_t* a, const uint8_t* panel, int col, int cols, int n,
    const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  __m512i acc[MR][NV];
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 2
    for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_setzero_si512();
  for (int q = 0; q < kq; ++q) {
    __m512i bv[NV];
#pragma GCC unroll 2
    for (int v = 0; v < NV; ++v)
      bv[v] = _mm512_loadu_si512(panel + (static_cast<size_t>(q) * kU8Panel + 16 * v) * 4);
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const int8_t* a4 = a + static_cast<size_t>(i + r) * k + 4 * q;
#pragma GCC unroll 2
      for (int v = 0; v < NV; ++v) DotU8S8Broadcast(acc[r][v], bv[v], a4);
    }
  }
  // Epilogue in vector registers: float, scale, bias, residual, ReLU.
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
    const int row = i + r;
    const __m512 scale = _mm512_set1_ps(w_scale[row] * x_scale);
    const __m512 bias = _mm512_set1_ps(e.bias ? e.bias[row] : 0.f);
#pragma GCC unroll 2
    for (int v = 0; v < NV; ++v) {
      const int left = cols - 16 * v;
      if (left <= 0) break;
      const __mmask16 mask = left >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << left) - 1);
      const size_t base = static_cast<size_t>(row) * n + col + 16 * v;
      __m512 x = _mm512_fmadd_ps(_mm512_cvtepi32_ps(acc[r][v]), scale, bias);
      if (e.residual) x = _mm512_add_ps(x, _mm512_maskz_loadu_ps(mask, e.residual + base));
      if (e.relu) x = _mm512_max_ps(x, _mm512_setzero_ps());
      _mm512_mask_storeu_ps(c + base, mask, x);
    }
  }
}

template <int NV>
__attribute__((target("avx512f,avx512bw,avx512vnni"), always_inline)) inline void VnniPanel(
    int row0, int row1, int kq, int k, const int8_t* a, const uint8_t* panel, int col, int cols,
    int n, const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  int i = row0;
  for (; i + kMr <= row1; i += kMr)
    VnniTile<kMr, NV>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
  if (i + 4 <= row1) {
    VnniTile<4, NV>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
    i += 4;
  }
  for (; i < row1; ++i) VnniTile<1, NV>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
}

}  // namespace

__attribute__((target("avx512f,avx512bw,avx512vnni"))) void GemmU8S8Vnni(
    int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a, const uint8_t* b,
    const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  const int kq = k / 4;
  for (int p = panel0; p < panel1; ++p) {
    const uint8_t* panel = b + static_cast<size_t>(p) * kq * kU8Panel * 4;
    const int col = p * kU8Panel, cols = std::min(kU8Panel, n - col);
    if (cols > 16)
      VnniPanel<2>(row0, row1, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
    else
      VnniPanel<1>(row0, row1, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
  }
}

}  // namespace hydra::fast
#endif
