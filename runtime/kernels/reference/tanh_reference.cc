#include <cmath>

#include "kernels/elementwise.h"

namespace hydra::ref {

void Tanh(int n, float* x) {
  for (int i = 0; i < n; ++i) x[i] = std::tanh(x[i]);
}

}  // namespace hydra::ref
