// The reference convs' loop (f32 and the integer convs): each output's sum
// of weight * input over its window (padding taps skipped), in the order
// ky, kx, input channel, in `Acc`; then finish(sum, channel, output index).
#pragma once

#include <cstddef>

#include "kernels/conv_shape.h"
#include "kernels/packing/weight_packing.h"

namespace hydra::ref {

// `in` [batch][H][W][Cin]; `weight` canonical, [Cout][Cin][k][k].
template <typename Acc, typename In, typename Weight, typename Finish>
void WindowSums(const ConvShape& s, const In* in, const Weight* weight, Finish finish) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel;
  for (int b = 0; b < s.batch; ++b) {
    for (int y = 0; y < oh; ++y) {
      for (int x = 0; x < ow; ++x) {
        const size_t o = ((static_cast<size_t>(b) * oh + y) * ow + x) * s.out_channels;
        for (int co = 0; co < s.out_channels; ++co) {
          Acc acc = 0;
          for (int ky = 0; ky < k; ++ky) {
            const int iy = y * s.stride - s.pad + ky;
            if (iy < 0 || iy >= s.in_height) continue;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = x * s.stride - s.pad + kx;
              if (ix < 0 || ix >= s.in_width) continue;
              const In* pixel =
                  in +
                  ((static_cast<size_t>(b) * s.in_height + iy) * s.in_width + ix) * s.in_channels;
              for (int ci = 0; ci < s.in_channels; ++ci)
                acc += Acc{weight[OihwIndex(s, co, ci, ky, kx)]} * Acc{pixel[ci]};
            }
          }
          finish(acc, co, o + co);
        }
      }
    }
  }
}

}  // namespace hydra::ref
