// 3x3 / 2 max pool, pad 1 (the ResNet stem) on NHWC: each output pixel is
// the elementwise max of its up to 9 input pixels' channel vectors
// (contiguous, so the inner loop vectorizes). The same maxima as the
// reference.
#include <algorithm>

#include "kernels/maxpool2d.h"

namespace hydra::fast {

void MaxPool3x3s2Rows(int height, int width, int channels, int row0, int row1, const float* in,
                      float* out) {
  const int oh = (height - 1) / 2 + 1, ow = (width - 1) / 2 + 1;
  for (int row = row0; row < row1; ++row) {
    const int b = row / oh, y = row % oh;
    const int top = std::max(0, 2 * y - 1), bottom = std::min(height - 1, 2 * y + 1);
    const float* image = in + static_cast<size_t>(b) * height * width * channels;
    for (int x = 0; x < ow; ++x) {
      const int left = std::max(0, 2 * x - 1), right = std::min(width - 1, 2 * x + 1);
      float* o = out + (static_cast<size_t>(row) * ow + x) * channels;
      const float* first = image + (static_cast<size_t>(top) * width + left) * channels;
      std::copy(first, first + channels, o);
      for (int iy = top; iy <= bottom; ++iy)
        for (int ix = left; ix <= right; ++ix) {
          const float* p = image + (static_cast<size_t>(iy) * width + ix) * channels;
          for (int c = 0; c < channels; ++c) o[c] = p[c] > o[c] ? p[c] : o[c];
        }
    }
  }
}

}  // namespace hydra::fast
