#include "kernels/elementwise.h"

namespace hydra::ref {

void Relu(int n, float* x) {
  for (int i = 0; i < n; ++i) x[i] = x[i] < 0.f ? 0.f : x[i];
}

}  // namespace hydra::ref
