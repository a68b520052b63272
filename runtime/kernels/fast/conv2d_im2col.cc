// Convolution as im2col into arena scratch followed by the fast GEMM.
// A 1x1 / stride 1 / pad 0 convolution is a plain GEMM on the input.
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

bool IsPointwise(const ConvShape& s) { return s.kernel == 1 && s.stride == 1 && s.pad == 0; }

}  // namespace

size_t ConvScratchFloats(const ConvShape& s) {
  if (IsPointwise(s)) return 0;
  return static_cast<size_t>(s.patch()) * s.out_height() * s.out_width();
}

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* scratch, float* out) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel;
  const int n = oh * ow;
  if (IsPointwise(s)) {
    Gemm(s.out_channels, n, s.in_channels, weight, in, e, out);
    return;
  }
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
        col += n;
      }
    }
  }
  Gemm(s.out_channels, n, s.patch(), weight, scratch, e, out);
}

}  // namespace hydra::fast
