// uint8 x int8 GEMM with AVX-512 VNNI: 8-row x 32-column tiles of vpdpbusd,
// the float epilogue done in vector registers.
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <algorithm>
#include <cstring>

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

// A few columns (a panel's last ones) as dot products along the depth: each
// column's bytes copied out of the panel, then 4 (or, past 4 columns, 2)
// weight rows at a time against them in full 64-byte vectors, however few the
// columns. The
// integers are exact, so the outputs equal the lane tiles'.
constexpr int kTailColumns = 8;
constexpr int kTailMaxDepth = 9 * 512;  // the deepest ResNet-18 conv

// R weight rows from row i against the T extracted columns.
template <int R, int T>
__attribute__((target("avx512f,avx512bw,avx512vnni"), always_inline)) inline void TailRows(
    int i, int k, const int8_t* a, const uint8_t (&column)[T][kTailMaxDepth], int col, int n,
    const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  const int k64 = k - k % 64;
  __m512i acc[R][T];
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
    for (int t = 0; t < T; ++t) acc[r][t] = _mm512_setzero_si512();
  for (int d = 0; d < k64; d += 64) {
    __m512i cv[T];
#pragma GCC unroll 8
    for (int t = 0; t < T; ++t) cv[t] = _mm512_load_si512(column[t] + d);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      const __m512i av = _mm512_loadu_si512(a + static_cast<size_t>(i + r) * k + d);
#pragma GCC unroll 8
      for (int t = 0; t < T; ++t) DotU8S8(acc[r][t], cv[t], av);
    }
  }
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    const int8_t* ar = a + static_cast<size_t>(i + r) * k;
    int32_t sums[T];
#pragma GCC unroll 8
    for (int t = 0; t < T; ++t) {
      sums[t] = SumLanes(acc[r][t]);
      for (int d = k64; d < k; ++d) sums[t] += int32_t{column[t][d]} * ar[d];
    }
    FinishU8S8Row(i + r, col, T, n, sums, w_scale, x_scale, e, c);
  }
}

template <int T>
__attribute__((target("avx512f,avx512bw,avx512vnni"), always_inline)) inline void TailDots(
    int row0, int row1, int kq, int k, const int8_t* a, const uint8_t* panel, int first, int col,
    int n, const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  alignas(64) uint8_t column[T][kTailMaxDepth];
  for (int t = 0; t < T; ++t)
    for (int q = 0; q < kq; ++q)
      std::memcpy(column[t] + 4 * q, panel + (static_cast<size_t>(q) * kU8Panel + first + t) * 4,
                  4);
  constexpr int kRows = T > 4 ? 2 : 4;  // at most 16 accumulators
  int i = row0;
  for (; i + kRows <= row1; i += kRows)
    TailRows<kRows, T>(i, k, a, column, col, n, w_scale, x_scale, e, c);
  for (; i < row1; ++i) TailRows<1, T>(i, k, a, column, col, n, w_scale, x_scale, e, c);
}

// Columns [first, first + count) of a panel, 1 <= count <= T.
template <int T>
__attribute__((target("avx512f,avx512bw,avx512vnni"), always_inline)) inline void TailColumnsUpTo(
    int count, int row0, int row1, int kq, int k, const int8_t* a, const uint8_t* panel, int first,
    int col, int n, const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  if constexpr (T > 0) {
    if (count == T)
      return TailDots<T>(row0, row1, kq, k, a, panel, first, col, n, w_scale, x_scale, e, c);
    TailColumnsUpTo<T - 1>(count, row0, row1, kq, k, a, panel, first, col, n, w_scale, x_scale, e,
                           c);
  }
}

__attribute__((target("avx512f,avx512bw,avx512vnni"))) void TailColumns(
    int count, int row0, int row1, int kq, int k, const int8_t* a, const uint8_t* panel, int first,
    int col, int n, const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  TailColumnsUpTo<kTailColumns>(count, row0, row1, kq, k, a, panel, first, col, n, w_scale, x_scale,
                                e, c);
}

}  // namespace

__attribute__((target("avx512f,avx512bw,avx512vnni"))) void GemmU8S8Vnni(
    int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a, const uint8_t* b,
    const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  const int kq = k / 4;
  for (int p = panel0; p < panel1; ++p) {
    const uint8_t* panel = b + static_cast<size_t>(p) * kq * kU8Panel * 4;
    const int col = p * kU8Panel, cols = std::min(kU8Panel, n - col);
    // A panel of 16 + a few (or only a few) columns: the few as dot products
    // instead of a mostly idle 16-lane vector.
    const int tail = cols > 16 ? cols - 16 : cols;
    if (tail <= kTailColumns && k <= kTailMaxDepth) {
      if (cols > 16) VnniPanel<1>(row0, row1, kq, k, a, panel, col, 16, n, w_scale, x_scale, e, c);
      TailColumns(tail, row0, row1, kq, k, a, panel, cols - tail, col + cols - tail, n, w_scale,
                  x_scale, e, c);
    } else if (cols > 16)
      VnniPanel<2>(row0, row1, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
    else
      VnniPanel<1>(row0, row1, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
  }
}

}  // namespace hydra::fast
#endif
