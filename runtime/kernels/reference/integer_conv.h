// The integer convs' reference body (int8 and int16): exact int32 sums of
// weight * quantized input over each window (padding 0), then
// out = float(sum) * (w_scale[c] * x_scale) + bias [+ residual] [ReLU].
#pragma once

#include <cstddef>
#include <cstdint>

#include "kernels/conv_shape.h"
#include "kernels/packing/weight_packing.h"

namespace hydra::ref {

// `in_q` [batch][H][W][Cin]; `weight` canonical, [Cout][Cin][k][k].
template <typename In, typename Weight>
void IntegerConv(const ConvShape& s, const In* in_q, const Weight* weight, const float* w_scale,
                 float x_scale, const ConvEpilogue& e, float* out) {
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
              const In* pixel =
                  in_q +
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
