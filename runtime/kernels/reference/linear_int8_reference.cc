#include <vector>

#include "kernels/linear.h"
#include "kernels/quantize.h"

namespace hydra::ref {

void LinearInt8(int n, int k, const int8_t* w, const float* w_scale, const float* b, const float* x,
                bool unsigned_input, float* y) {
  std::vector<int32_t> q(k);  // reference path: clarity over allocation
  float x_scale;
  if (unsigned_input) {
    std::vector<uint8_t> u(k);
    x_scale = U8Scale(k, x);
    QuantizeU8(k, x, x_scale, u.data());
    for (int j = 0; j < k; ++j) q[j] = u[j];
  } else {
    std::vector<int8_t> v(k);
    x_scale = S8Scale(k, x);
    QuantizeS8(k, x, x_scale, v.data());
    for (int j = 0; j < k; ++j) q[j] = v[j];
  }
  for (int i = 0; i < n; ++i) {
    int32_t acc = 0;
    for (int j = 0; j < k; ++j) acc += int32_t{w[static_cast<size_t>(i) * k + j]} * q[j];
    y[i] = static_cast<float>(acc) * (w_scale[i] * x_scale) + (b ? b[i] : 0.f);
  }
}

}  // namespace hydra::ref
