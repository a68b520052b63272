#include "kernels/linear.h"

namespace hydra::ref {

void Linear(int n, int k, const float* w, const float* b, const float* x, float* y) {
  for (int i = 0; i < n; ++i) {
    float acc = b ? b[i] : 0.f;
    for (int j = 0; j < k; ++j) acc += w[static_cast<size_t>(i) * k + j] * x[j];
    y[i] = acc;
  }
}

}  // namespace hydra::ref
