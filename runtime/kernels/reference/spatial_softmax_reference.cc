#include <cmath>

#include "kernels/kernels.h"
#include "kernels/linspace.h"

namespace hydra::ref {

void SpatialSoftmax(int channels, int height, int width, size_t channel_stride, int keypoints,
                    float temperature, const float* in, const float* weight, const float* bias,
                    float* out) {
  const int hw = height * width;
  for (int k = 0; k < keypoints; ++k) {
    // logits over positions; max-subtracted softmax
    float max_logit = -INFINITY;
    for (int p = 0; p < hw; ++p) {
      float acc = bias[k];
      for (int c = 0; c < channels; ++c)
        acc += weight[k * channels + c] * in[c * channel_stride + p];
      const float logit = acc / temperature;
      max_logit = logit > max_logit ? logit : max_logit;
    }
    float sum = 0.f, ex = 0.f, ey = 0.f;
    for (int p = 0; p < hw; ++p) {
      float acc = bias[k];
      for (int c = 0; c < channels; ++c)
        acc += weight[k * channels + c] * in[c * channel_stride + p];
      const float e = std::exp(acc / temperature - max_logit);
      sum += e;
      ex += e * Linspace(p % width, width);
      ey += e * Linspace(p / width, height);
    }
    out[2 * k] = ex / sum;
    out[2 * k + 1] = ey / sum;
  }
}

}  // namespace hydra::ref
