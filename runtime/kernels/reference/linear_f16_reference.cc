#include "kernels/half.h"
#include "kernels/linear.h"

namespace hydra::ref {

void LinearF16(int n, int k, const uint16_t* w, const float* b, const float* x, float* y) {
  for (int i = 0; i < n; ++i) {
    float acc = b ? b[i] : 0.f;
    for (int j = 0; j < k; ++j) acc += HalfToFloat(w[static_cast<size_t>(i) * k + j]) * x[j];
    y[i] = acc;
  }
}

}  // namespace hydra::ref
