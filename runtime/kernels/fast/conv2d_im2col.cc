// Convolution as im2col into arena scratch (rows padded to whole vectors)
// followed by the fast GEMM.
#include "kernels/kernels.h"

namespace hydra::fast {

size_t ConvScratchFloats(const ConvShape& s) {
  return static_cast<size_t>(s.patch()) * GemmLdb(s.out_height() * s.out_width());
}

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* scratch, float* out) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel;
  const int ldb = GemmLdb(oh * ow);
  float* col = scratch;
  for (int ci = 0; ci < s.in_channels; ++ci) {
    const float* plane = in + static_cast<size_t>(ci) * s.in_height * s.in_width;
    for (int ky = 0; ky < k; ++ky) {
      for (int kx = 0; kx < k; ++kx) {
        for (int y = 0; y < oh; ++y) {
          const int iy = y * s.stride - s.pad + ky;
          float* dst = col + y * ow;
          if (iy < 0 || iy >= s.in_height) {
            for (int x = 0; x < ow; ++x) dst[x] = 0.f;
            continue;
          }
          const float* src = plane + static_cast<size_t>(iy) * s.in_width;
          for (int x = 0; x < ow; ++x) {
            const int ix = x * s.stride - s.pad + kx;
            dst[x] = (ix < 0 || ix >= s.in_width) ? 0.f : src[ix];
          }
        }
        col += ldb;
      }
    }
  }
  Gemm(s.out_channels, oh * ow, s.patch(), weight, scratch, ldb, e, out);
}

}  // namespace hydra::fast
