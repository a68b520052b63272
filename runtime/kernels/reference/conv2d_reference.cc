#include "kernels/conv2d.h"
#include "kernels/packing/weight_packing.h"

namespace hydra::ref {

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* out) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel;
  for (int b = 0; b < s.batch; ++b) {
    for (int y = 0; y < oh; ++y) {
      for (int x = 0; x < ow; ++x) {
        const size_t o = ((static_cast<size_t>(b) * oh + y) * ow + x) * s.out_channels;
        for (int co = 0; co < s.out_channels; ++co) {
          float acc = 0.f;
          for (int ky = 0; ky < k; ++ky) {
            const int iy = y * s.stride - s.pad + ky;
            if (iy < 0 || iy >= s.in_height) continue;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = x * s.stride - s.pad + kx;
              if (ix < 0 || ix >= s.in_width) continue;
              const float* pixel =
                  in +
                  ((static_cast<size_t>(b) * s.in_height + iy) * s.in_width + ix) * s.in_channels;
              for (int ci = 0; ci < s.in_channels; ++ci)
                acc += weight[OihwIndex(s, co, ci, ky, kx)] * pixel[ci];
            }
          }
          out[o + co] = e.Apply(acc, co, o + co);
        }
      }
    }
  }
}

}  // namespace hydra::ref
