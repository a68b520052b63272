// 3x3 / 2 max pool, pad 1 (the ResNet stem) on NHWC: each output pixel's
// channels, 16 at a time in one vector (V16), start at -Inf and take
// `v > m ? v : m` over the pixel's up to 9 input pixels, as the reference
// does per channel, so the maxima are the same bits (NaN inputs skipped, the
// first of equal zeros kept); one store per output vector. One body per x86
// ISA (HYDRA_ISA_VARIANTS): the kernel table's maxpool.
#include <algorithm>
#include <cmath>

#include "kernels/fast/simd.h"
#include "kernels/maxpool2d.h"

namespace hydra::fast {
namespace {

__attribute__((always_inline)) inline void PoolBody(int height, int width, int channels, int row0,
                                                    int row1, const float* in, float* out) {
  const int oh = (height - 1) / 2 + 1, ow = (width - 1) / 2 + 1;
  for (int row = row0; row < row1; ++row) {
    const int b = row / oh, y = row % oh;
    const int top = std::max(0, 2 * y - 1), bottom = std::min(height - 1, 2 * y + 1);
    const float* image = in + static_cast<size_t>(b) * height * width * channels;
    for (int x = 0; x < ow; ++x) {
      const int left = std::max(0, 2 * x - 1), right = std::min(width - 1, 2 * x + 1);
      float* o = out + (static_cast<size_t>(row) * ow + x) * channels;
      auto tap = [&](int iy, int ix) {
        return image + (static_cast<size_t>(iy) * width + ix) * channels;
      };
      int c = 0;
      for (; c + kLanes<V16> <= channels; c += kLanes<V16>) {
        V16 m = V16{} - INFINITY;
        for (int iy = top; iy <= bottom; ++iy)
          for (int ix = left; ix <= right; ++ix) {
            const V16 v = LoadVec<V16>(tap(iy, ix) + c);
            m = v > m ? v : m;
          }
        StoreVec(o + c, m);
      }
      for (; c < channels; ++c) {
        float m = -INFINITY;
        for (int iy = top; iy <= bottom; ++iy)
          for (int ix = left; ix <= right; ++ix) {
            const float v = tap(iy, ix)[c];
            m = v > m ? v : m;
          }
        o[c] = m;
      }
    }
  }
}

HYDRA_ISA_VARIANTS(void, Pool, PoolBody,
                   (int height, int width, int channels, int row0, int row1, const float* in,
                    float* out),
                   (height, width, channels, row0, row1, in, out))

}  // namespace
}  // namespace hydra::fast

namespace hydra {

void InitMaxPool(CpuLevel level, KernelTable* t) {
  t->maxpool3x3s2 = fast::PoolFor(level);
  t->maxpool_isa = fast::IsaVariantName(level);
}

}  // namespace hydra
