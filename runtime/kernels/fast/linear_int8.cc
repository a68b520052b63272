// int8 GEMV: int8 weights x uint8 activations (signed ones offset by 128)
// with VNNI vpdpbusd, corrected by zero_point * row sum; portable loops
// without VNNI.
#include <cstring>

#include "kernels/kernels.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace hydra::fast {
namespace {

inline float Finish(int i, int32_t dot_biased, const float* w_scale, const int32_t* row_sums,
                    int zero_point, float x_scale, const float* b) {
  const int32_t dot = dot_biased - zero_point * row_sums[i];
  return static_cast<float>(dot) * (w_scale[i] * x_scale) + (b ? b[i] : 0.f);
}

void RowsPortable(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                  const int32_t* row_sums, const uint8_t* x, int zero_point, float x_scale,
                  const float* b, float* y) {
  for (int i = row0; i < row1; ++i) {
    const int8_t* r = w + static_cast<size_t>(i) * k;
    int32_t acc = 0;
    for (int j = 0; j < k; ++j) acc += int32_t{r[j]} * x[j];
    y[i] = Finish(i, acc, w_scale, row_sums, zero_point, x_scale, b);
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// Horizontal sum (GCC 12's _mm512_reduce_add_epi32 trips -Wmaybe-uninitialized).
__attribute__((target("avx512f"))) inline int32_t SumLanes(__m512i v) {
  alignas(64) int32_t lanes[16];
  _mm512_store_si512(lanes, v);
  int32_t s = 0;
  for (int32_t x : lanes) s += x;
  return s;
}

__attribute__((target("avx512f,avx512bw,avx512vnni"))) void RowsVnni(
    int row0, int row1, int k, const int8_t* w, const float* w_scale, const int32_t* row_sums,
    const uint8_t* x, int zero_point, float x_scale, const float* b, float* y) {
  const int k64 = k - k % 64;
  int i = row0;
  for (; i + 4 <= row1; i += 4) {
    const int8_t* r = w + static_cast<size_t>(i) * k;
    __m512i a0 = _mm512_setzero_si512(), a1 = a0, a2 = a0, a3 = a0;
    for (int j = 0; j < k64; j += 64) {
      const __m512i xv = _mm512_loadu_si512(x + j);
      a0 = _mm512_dpbusd_epi32(a0, xv, _mm512_loadu_si512(r + j));
      a1 = _mm512_dpbusd_epi32(a1, xv, _mm512_loadu_si512(r + k + j));
      a2 = _mm512_dpbusd_epi32(a2, xv, _mm512_loadu_si512(r + 2 * k + j));
      a3 = _mm512_dpbusd_epi32(a3, xv, _mm512_loadu_si512(r + 3 * k + j));
    }
    int32_t s[4] = {SumLanes(a0), SumLanes(a1), SumLanes(a2), SumLanes(a3)};
    for (int t = 0; t < 4; ++t) {
      for (int j = k64; j < k; ++j) s[t] += int32_t{r[t * k + j]} * x[j];
      y[i + t] = Finish(i + t, s[t], w_scale, row_sums, zero_point, x_scale, b);
    }
  }
  RowsPortable(i, row1, k, w, w_scale, row_sums, x, zero_point, x_scale, b, y);
}
#endif

using RowsFn = void (*)(int, int, int, const int8_t*, const float*, const int32_t*,
                        const uint8_t*, int, float, const float*, float*);

RowsFn Select() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx512vnni") && __builtin_cpu_supports("avx512bw")) return RowsVnni;
#endif
  return RowsPortable;
}

}  // namespace

void LinearInt8Rows(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                    const int32_t* row_sums, const uint8_t* x_u8, int zero_point, float x_scale,
                    const float* b, float* y) {
  static const RowsFn impl = Select();
  impl(row0, row1, k, w, w_scale, row_sums, x_u8, zero_point, x_scale, b, y);
}

}  // namespace hydra::fast
