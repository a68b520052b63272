// fast::TransposeToNhwc: a channel-major conv product into the NHWC output,
// with the residual and ReLU of the epilogue, in 16 x 16 blocks so both
// sides are read and written a cache line at a time.
#include <algorithm>

#include "kernels/conv2d_int8.h"

namespace hydra::fast {

void TransposeToNhwc(int channels, int pixels, const float* chw, const ConvEpilogue& e, int p0,
                     int p1, float* out) {
  constexpr int kBlock = 16;
  for (int pb = p0; pb < p1; pb += kBlock) {
    const int pe = std::min(p1, pb + kBlock);
    for (int cb = 0; cb < channels; cb += kBlock) {
      const int ce = std::min(channels, cb + kBlock);
      for (int p = pb; p < pe; ++p) {
        const size_t o = static_cast<size_t>(p) * channels;
        for (int c = cb; c < ce; ++c) {
          float v = chw[static_cast<size_t>(c) * pixels + p];
          if (e.residual) v += e.residual[o + c];
          out[o + c] = (e.relu && v < 0.f) ? 0.f : v;
        }
      }
    }
  }
}

}  // namespace hydra::fast
