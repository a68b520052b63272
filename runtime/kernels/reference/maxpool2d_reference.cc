#include <limits>

#include "kernels/maxpool2d.h"

namespace hydra::ref {

void MaxPool2d(int images, int height, int width, int channels, int kernel, int stride, int pad,
               const float* in, float* out) {
  const int oh = (height + 2 * pad - kernel) / stride + 1;
  const int ow = (width + 2 * pad - kernel) / stride + 1;
  for (int b = 0; b < images; ++b) {
    for (int y = 0; y < oh; ++y) {
      for (int x = 0; x < ow; ++x) {
        for (int c = 0; c < channels; ++c) {
          float m = -std::numeric_limits<float>::infinity();
          for (int ky = 0; ky < kernel; ++ky) {
            const int iy = y * stride - pad + ky;
            if (iy < 0 || iy >= height) continue;
            for (int kx = 0; kx < kernel; ++kx) {
              const int ix = x * stride - pad + kx;
              if (ix < 0 || ix >= width) continue;
              const float v =
                  in[((static_cast<size_t>(b) * height + iy) * width + ix) * channels + c];
              if (v > m) m = v;
            }
          }
          out[((static_cast<size_t>(b) * oh + y) * ow + x) * channels + c] = m;
        }
      }
    }
  }
}

}  // namespace hydra::ref
