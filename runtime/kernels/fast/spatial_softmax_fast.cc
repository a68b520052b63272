// SpatialSoftmax with the 1x1 keypoint conv computed once into a logits
// buffer (the reference recomputes it for the softmax pass), channels in the
// same order so the sums match it.
#include <cmath>

#include "kernels/kernels.h"
#include "kernels/linspace.h"

namespace hydra::fast {

void SpatialSoftmax(int channels, int height, int width, size_t channel_stride, int keypoints,
                    float temperature, const float* in, const float* weight, const float* bias,
                    float* logits, float* out) {
  const int hw = height * width;
  for (int k = 0; k < keypoints; ++k) {
    float* l = logits + static_cast<size_t>(k) * hw;
    for (int p = 0; p < hw; ++p) l[p] = bias[k];
    for (int c = 0; c < channels; ++c) {
      const float w = weight[static_cast<size_t>(k) * channels + c];
      const float* plane = in + c * channel_stride;
      for (int p = 0; p < hw; ++p) l[p] += w * plane[p];
    }
    float max_logit = -INFINITY;
    for (int p = 0; p < hw; ++p) {
      l[p] /= temperature;
      max_logit = l[p] > max_logit ? l[p] : max_logit;
    }
    float sum = 0.f, ex = 0.f, ey = 0.f;
    for (int p = 0; p < hw; ++p) {
      const float e = std::exp(l[p] - max_logit);
      sum += e;
      ex += e * Linspace(p % width, width);
      ey += e * Linspace(p / width, height);
    }
    out[2 * k] = ex / sum;
    out[2 * k + 1] = ey / sum;
  }
}

}  // namespace hydra::fast
