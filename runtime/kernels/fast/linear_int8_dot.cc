// int8 GEMV with aarch64 SDOT: x flipped to int8 (x ^ 0x80 = x - 128), four weight rows per pass
// against one 16-byte slice of it (each weight byte read once), 128 * row sum added back.
#if defined(__aarch64__)
#include <arm_neon.h>

#include <cstddef>

#include "kernels/fast/linear_int8.h"

namespace hydra::fast {

__attribute__((target("arch=armv8.2-a+dotprod"))) void LinearInt8RowsDot(
    int row0, int row1, int k, const int8_t* w, const float* w_scale, const int32_t* row_sums,
    const uint8_t* x, int zero_point, float x_scale, const float* b, float* y) {
  const int k16 = k - k % 16;
  int i = row0;
  for (; i + 4 <= row1; i += 4) {
    const int8_t* r = w + static_cast<size_t>(i) * k;
    int32x4_t a0 = vdupq_n_s32(0), a1 = a0, a2 = a0, a3 = a0;
    for (int j = 0; j < k16; j += 16) {
      const int8x16_t xv = vreinterpretq_s8_u8(veorq_u8(vld1q_u8(x + j), vdupq_n_u8(0x80)));
      a0 = vdotq_s32(a0, vld1q_s8(r + j), xv);
      a1 = vdotq_s32(a1, vld1q_s8(r + k + j), xv);
      a2 = vdotq_s32(a2, vld1q_s8(r + 2 * k + j), xv);
      a3 = vdotq_s32(a3, vld1q_s8(r + 3 * k + j), xv);
    }
    int32_t s[4] = {vaddvq_s32(a0), vaddvq_s32(a1), vaddvq_s32(a2), vaddvq_s32(a3)};
    for (int t = 0; t < 4; ++t) {
      for (int j = k16; j < k; ++j) s[t] += int32_t{r[t * k + j]} * (x[j] - 128);
      const int32_t dot = s[t] + 128 * row_sums[i + t];  // sum w * x_u8
      y[i + t] = FinishLinearInt8(i + t, dot, w_scale, row_sums, zero_point, x_scale, b);
    }
  }
  LinearInt8RowsPortable(i, row1, k, w, w_scale, row_sums, x, zero_point, x_scale, b, y);
}

}  // namespace hydra::fast
#endif
