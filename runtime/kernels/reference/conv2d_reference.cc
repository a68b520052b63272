#include "kernels/kernels.h"

namespace hydra::ref {

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* out) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel, nb = s.batch;
  for (int co = 0; co < s.out_channels; ++co) {
    for (int b = 0; b < nb; ++b) {
      for (int y = 0; y < oh; ++y) {
        for (int x = 0; x < ow; ++x) {
          float acc = e.bias ? e.bias[co] : 0.f;
          for (int ci = 0; ci < s.in_channels; ++ci) {
            for (int ky = 0; ky < k; ++ky) {
              const int iy = y * s.stride - s.pad + ky;
              if (iy < 0 || iy >= s.in_height) continue;
              for (int kx = 0; kx < k; ++kx) {
                const int ix = x * s.stride - s.pad + kx;
                if (ix < 0 || ix >= s.in_width) continue;
                acc += weight[((co * s.in_channels + ci) * k + ky) * k + kx] *
                       in[((ci * nb + b) * s.in_height + iy) * s.in_width + ix];
              }
            }
          }
          const int o = ((co * nb + b) * oh + y) * ow + x;
          if (e.residual) acc += e.residual[o];
          out[o] = (e.relu && acc < 0.f) ? 0.f : acc;
        }
      }
    }
  }
}

}  // namespace hydra::ref
