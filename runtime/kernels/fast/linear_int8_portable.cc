// int8 GEMV in plain loops: the fallback, and the row tail of the others.
#include <cstddef>

#include "kernels/fast/linear_int8.h"

namespace hydra::fast {

void LinearInt8RowsPortable(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                            const int32_t* row_sums, const uint8_t* x, int zero_point,
                            float x_scale, const float* b, float* y) {
  for (int i = row0; i < row1; ++i) {
    const int8_t* r = w + static_cast<size_t>(i) * k;
    int32_t acc = 0;
    for (int j = 0; j < k; ++j) acc += int32_t{r[j]} * x[j];
    y[i] = FinishLinearInt8(i, acc, w_scale, row_sums, zero_point, x_scale, b);
  }
}

}  // namespace hydra::fast
