// uint8 x int8 GEMM in plain loops: the fallback on CPUs without VNNI, AVX2
// or SDOT.
#include <algorithm>

#include "kernels/fast/gemm_u8s8.h"

namespace hydra::fast {

void GemmU8S8Portable(int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a,
                      const uint8_t* b, const float* w_scale, float x_scale, const ConvEpilogue& e,
                      float* c) {
  const int kq = k / 4;
  for (int p = panel0; p < panel1; ++p) {
    const uint8_t* panel = b + static_cast<size_t>(p) * kq * kU8Panel * 4;
    const int cols = std::min(kU8Panel, n - p * kU8Panel);
    for (int i = row0; i < row1; ++i) {
      int32_t acc[kU8Panel] = {};
      const int8_t* ar = a + static_cast<size_t>(i) * k;
      for (int q = 0; q < kq; ++q) {
        const uint8_t* bq = panel + static_cast<size_t>(q) * kU8Panel * 4;
        for (int j = 0; j < kU8Panel; ++j)
          for (int t = 0; t < 4; ++t) acc[j] += int32_t{bq[j * 4 + t]} * ar[4 * q + t];
      }
      FinishU8S8Row(i, p * kU8Panel, cols, n, acc, w_scale, x_scale, e, c);
    }
  }
}

}  // namespace hydra::fast
