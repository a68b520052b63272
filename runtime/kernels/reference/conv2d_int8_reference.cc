#include <vector>

#include "kernels/kernels.h"
#include "kernels/quantize.h"

namespace hydra::ref {

void Conv2dInt8(const ConvShape& s, const float* in, const int8_t* weight, const float* w_scale,
                const ConvEpilogue& e, float* out) {
  const size_t in_n = static_cast<size_t>(s.in_channels) * s.batch * s.in_height * s.in_width;
  std::vector<uint8_t> q(in_n);  // reference path: clarity over allocation
  const float x_scale = U8Scale(in_n, in);
  QuantizeU8(in_n, in, x_scale, q.data());
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel, nb = s.batch;
  const int c4 = s.int8_channels();  // the weights' channel stride
  for (int co = 0; co < s.out_channels; ++co) {
    const float scale = w_scale[co] * x_scale;
    for (int b = 0; b < nb; ++b) {
      for (int y = 0; y < oh; ++y) {
        for (int x = 0; x < ow; ++x) {
          int32_t acc = 0;
          for (int ci = 0; ci < s.in_channels; ++ci) {
            for (int ky = 0; ky < k; ++ky) {
              const int iy = y * s.stride - s.pad + ky;
              if (iy < 0 || iy >= s.in_height) continue;
              for (int kx = 0; kx < k; ++kx) {
                const int ix = x * s.stride - s.pad + kx;
                if (ix < 0 || ix >= s.in_width) continue;
                acc += int32_t{weight[((co * k + ky) * k + kx) * c4 + ci]} *
                       int32_t{q[((ci * nb + b) * s.in_height + iy) * s.in_width + ix]};
              }
            }
          }
          const int o = ((co * nb + b) * oh + y) * ow + x;
          float v = static_cast<float>(acc) * scale + (e.bias ? e.bias[co] : 0.f);
          if (e.residual) v += e.residual[o];
          out[o] = (e.relu && v < 0.f) ? 0.f : v;
        }
      }
    }
  }
}

}  // namespace hydra::ref
