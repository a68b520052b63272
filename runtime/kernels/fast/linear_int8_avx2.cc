// int8 GEMV with AVX2 (no VNNI): weights and x widened to int16, exact pair
// sums by vpmaddwd, four weight rows per pass so each weight byte is read once.
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <cstddef>

#include "kernels/fast/linear_int8.h"

namespace hydra::fast {
namespace {

__attribute__((target("avx2,fma"))) inline __m256i Widen(const int8_t* p) {
  return _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
}

}  // namespace

__attribute__((target("avx2,fma"))) void LinearInt8RowsAvx2(
    int row0, int row1, int k, const int8_t* w, const float* w_scale, const int32_t* row_sums,
    const uint8_t* x, int zero_point, float x_scale, const float* b, float* y) {
  const int k16 = k - k % 16;
  int i = row0;
  for (; i + 4 <= row1; i += 4) {
    const int8_t* r = w + static_cast<size_t>(i) * k;
    __m256i a0 = _mm256_setzero_si256(), a1 = a0, a2 = a0, a3 = a0;
    for (int j = 0; j < k16; j += 16) {
      const __m256i xv =
          _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(x + j)));
      a0 = _mm256_add_epi32(a0, _mm256_madd_epi16(xv, Widen(r + j)));
      a1 = _mm256_add_epi32(a1, _mm256_madd_epi16(xv, Widen(r + k + j)));
      a2 = _mm256_add_epi32(a2, _mm256_madd_epi16(xv, Widen(r + 2 * k + j)));
      a3 = _mm256_add_epi32(a3, _mm256_madd_epi16(xv, Widen(r + 3 * k + j)));
    }
    // Lanes of a0..a3 summed: the four dot products in one 128-bit vector.
    const __m256i h = _mm256_hadd_epi32(_mm256_hadd_epi32(a0, a1), _mm256_hadd_epi32(a2, a3));
    alignas(16) int32_t s[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(s),
                    _mm_add_epi32(_mm256_castsi256_si128(h), _mm256_extracti128_si256(h, 1)));
    for (int t = 0; t < 4; ++t) {
      for (int j = k16; j < k; ++j) s[t] += int32_t{r[t * k + j]} * x[j];
      y[i + t] = FinishLinearInt8(i + t, s[t], w_scale, row_sums, zero_point, x_scale, b);
    }
  }
  LinearInt8RowsPortable(i, row1, k, w, w_scale, row_sums, x, zero_point, x_scale, b, y);
}

}  // namespace hydra::fast
#endif
