#include <cmath>

#include "kernels/linspace.h"
#include "kernels/spatial_softmax.h"

namespace hydra::ref {

void SpatialSoftmax(int channels, int height, int width, int keypoints, float temperature,
                    const float* in, const float* weight, const float* bias, float* out) {
  const int hw = height * width;
  auto logit = [&](int k, int p) {
    float acc = bias[k];
    for (int c = 0; c < channels; ++c)
      acc += weight[k * channels + c] * in[static_cast<size_t>(p) * channels + c];
    return acc / temperature;
  };
  for (int k = 0; k < keypoints; ++k) {
    // max-subtracted softmax over positions
    float max_logit = -INFINITY;
    for (int p = 0; p < hw; ++p) max_logit = std::fmax(max_logit, logit(k, p));
    float sum = 0.f, ex = 0.f, ey = 0.f;
    for (int p = 0; p < hw; ++p) {
      const float e = std::exp(logit(k, p) - max_logit);
      sum += e;
      ex += e * Linspace(p % width, width);
      ey += e * Linspace(p / width, height);
    }
    out[2 * k] = ex / sum;
    out[2 * k + 1] = ey / sum;
  }
}

}  // namespace hydra::ref
