// 3x3 / 2 max pool, pad 1 (the ResNet stem): the max of the three input rows
// of an output row first (contiguous, vectorizes), then of three columns.
// The same maxima as the reference.
#include <algorithm>

#include "kernels/kernels.h"

namespace hydra::fast {

void MaxPool3x3s2(int planes, int height, int width, float* row_max, const float* in, float* out) {
  const int oh = (height - 1) / 2 + 1, ow = (width - 1) / 2 + 1;
  for (int c = 0; c < planes; ++c) {
    const float* plane = in + static_cast<size_t>(c) * height * width;
    for (int y = 0; y < oh; ++y) {
      const int top = std::max(0, 2 * y - 1), bottom = std::min(height - 1, 2 * y + 1);
      const float* r = plane + static_cast<size_t>(top) * width;
      std::copy(r, r + width, row_max);
      for (int iy = top + 1; iy <= bottom; ++iy) {
        r = plane + static_cast<size_t>(iy) * width;
        for (int x = 0; x < width; ++x) row_max[x] = r[x] > row_max[x] ? r[x] : row_max[x];
      }
      float* o = out + (static_cast<size_t>(c) * oh + y) * ow;
      for (int x = 0; x < ow; ++x) {
        const int left = std::max(0, 2 * x - 1), right = std::min(width - 1, 2 * x + 1);
        float m = row_max[left];
        for (int ix = left + 1; ix <= right; ++ix) m = row_max[ix] > m ? row_max[ix] : m;
        o[x] = m;
      }
    }
  }
}

}  // namespace hydra::fast
