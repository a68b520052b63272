// The SpatialSoftmax coordinate grids, shared by the reference and fast kernels.
#pragma once

namespace hydra {

// numpy.linspace(-1, 1, n)[i] in float64, rounded to float32 as the exporter does.
inline float Linspace(int i, int n) {
  if (n == 1) return -1.f;
  if (i == n - 1) return 1.f;
  return static_cast<float>(-1.0 + i * (2.0 / (n - 1)));
}

}  // namespace hydra
