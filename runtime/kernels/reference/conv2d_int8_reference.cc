#include <vector>

#include "kernels/conv2d_int8.h"
#include "kernels/packing/weight_packing.h"
#include "kernels/quantize.h"

namespace hydra::ref {

void Conv2dInt8(const ConvShape& s, const float* in, const int8_t* weight, const float* w_scale,
                const ConvEpilogue& e, float* out) {
  const size_t in_n = static_cast<size_t>(s.in_channels) * s.in_pixels();
  std::vector<uint8_t> q(in_n);  // reference path: clarity over allocation
  const float x_scale = U8Scale(in_n, in);
  QuantizeU8(in_n, in, x_scale, q.data());
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel;
  for (int b = 0; b < s.batch; ++b) {
    for (int y = 0; y < oh; ++y) {
      for (int x = 0; x < ow; ++x) {
        const size_t o = ((static_cast<size_t>(b) * oh + y) * ow + x) * s.out_channels;
        for (int co = 0; co < s.out_channels; ++co) {
          int32_t acc = 0;
          for (int ky = 0; ky < k; ++ky) {
            const int iy = y * s.stride - s.pad + ky;
            if (iy < 0 || iy >= s.in_height) continue;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = x * s.stride - s.pad + kx;
              if (ix < 0 || ix >= s.in_width) continue;
              const uint8_t* pixel =
                  q.data() +
                  ((static_cast<size_t>(b) * s.in_height + iy) * s.in_width + ix) * s.in_channels;
              for (int ci = 0; ci < s.in_channels; ++ci)
                acc += int32_t{weight[OihwIndex(s, co, ci, ky, kx)]} * int32_t{pixel[ci]};
            }
          }
          float v = static_cast<float>(acc) * (w_scale[co] * x_scale) + (e.bias ? e.bias[co] : 0.f);
          if (e.residual) v += e.residual[o + co];
          out[o + co] = (e.relu && v < 0.f) ? 0.f : v;
        }
      }
    }
  }
}

}  // namespace hydra::ref
