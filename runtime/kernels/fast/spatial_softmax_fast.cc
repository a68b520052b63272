// SpatialSoftmax on one NHWC image with the 1x1 keypoint conv computed once
// into a logits buffer (the reference recomputes it for the softmax pass),
// each logit one vectorized dot product of the pixel's channels.
#include <cmath>

#include "kernels/fast/simd.h"
#include "kernels/linspace.h"
#include "kernels/spatial_softmax.h"

namespace hydra::fast {
namespace {

__attribute__((always_inline)) inline float Dot(int n, const float* a, const float* b) {
  V8 acc = {};
  int i = 0;
  for (; i + 8 <= n; i += 8) acc += LoadVec<V8>(a + i) * LoadVec<V8>(b + i);
  float s = SumVec(acc);
  for (; i < n; ++i) s += a[i] * b[i];
  return s;
}

__attribute__((always_inline)) inline void LogitsBody(int channels, int pixels, int keypoints,
                                                      float temperature, const float* in,
                                                      const float* weight, const float* bias,
                                                      float* logits) {
  for (int k = 0; k < keypoints; ++k)
    for (int p = 0; p < pixels; ++p)
      logits[static_cast<size_t>(k) * pixels + p] =
          (bias[k] + Dot(channels, weight + static_cast<size_t>(k) * channels,
                         in + static_cast<size_t>(p) * channels)) /
          temperature;
}

HYDRA_ISA_VARIANTS(void, Logits, LogitsBody,
                   (int channels, int pixels, int keypoints, float temperature, const float* in,
                    const float* weight, const float* bias, float* logits),
                   (channels, pixels, keypoints, temperature, in, weight, bias, logits))

}  // namespace

void SpatialSoftmax(const KernelTable& t, int channels, int height, int width, int keypoints,
                    float temperature, const float* in, const float* weight, const float* bias,
                    float* logits, float* out) {
  const int hw = height * width;
  t.softmax_logits(channels, hw, keypoints, temperature, in, weight, bias, logits);
  for (int k = 0; k < keypoints; ++k) {
    const float* l = logits + static_cast<size_t>(k) * hw;
    float max_logit = -INFINITY;
    for (int p = 0; p < hw; ++p) max_logit = l[p] > max_logit ? l[p] : max_logit;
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

namespace hydra {

void InitSpatialSoftmax(CpuLevel level, KernelTable* t) {
  t->softmax_logits = fast::LogitsFor(level);
}

}  // namespace hydra
