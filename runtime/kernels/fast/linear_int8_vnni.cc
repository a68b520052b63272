// int8 GEMV with AVX-512 VNNI: four weight rows per pass against one
// 64-byte slice of x, so each weight byte is read once.
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <cstddef>

#include "kernels/fast/linear_int8.h"
#include "kernels/fast/vnni_dot.h"

namespace hydra::fast {

__attribute__((target("avx512f,avx512bw,avx512vnni"))) void LinearInt8RowsVnni(
    int row0, int row1, int k, const int8_t* w, const float* w_scale, const int32_t* row_sums,
    const uint8_t* x, int zero_point, float x_scale, const float* b, float* y) {
  const int k64 = k - k % 64;
  int i = row0;
  for (; i + 4 <= row1; i += 4) {
    const int8_t* r = w + static_cast<size_t>(i) * k;
    __m512i a0 = _mm512_setzero_si512(), a1 = a0, a2 = a0, a3 = a0;
    for (int j = 0; j < k64; j += 64) {
      const __m512i xv = _mm512_loadu_si512(x + j);
      DotU8S8(a0, xv, r + j);
      DotU8S8(a1, xv, r + k + j);
      DotU8S8(a2, xv, r + 2 * k + j);
      DotU8S8(a3, xv, r + 3 * k + j);
    }
    int32_t s[4] = {SumLanes(a0), SumLanes(a1), SumLanes(a2), SumLanes(a3)};
    for (int t = 0; t < 4; ++t) {
      for (int j = k64; j < k; ++j) s[t] += int32_t{r[t * k + j]} * x[j];
      y[i + t] = FinishLinearInt8(i + t, s[t], w_scale, row_sums, zero_point, x_scale, b);
    }
  }
  LinearInt8RowsPortable(i, row1, k, w, w_scale, row_sums, x, zero_point, x_scale, b, y);
}

}  // namespace hydra::fast
#endif
