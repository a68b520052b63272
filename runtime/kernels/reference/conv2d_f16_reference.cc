// The f16 compute conv's arithmetic (kernels.h), emulated exactly with
// portable scalar code: half rounding of every fused step (FmaHalf), padding
// taps as zero values, chunks of kF16ConvChunk values per kernel row.
#include <algorithm>

#include "kernels/half.h"
#include "kernels/kernels.h"

namespace hydra::ref {

void RoundToHalf(size_t n, const float* in, uint16_t* out) {
  for (size_t i = 0; i < n; ++i) out[i] = FloatToHalf(in[i]);
}

void Conv2dF16(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
               const ConvEpilogue& e, float* out) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel, cin = s.in_channels;
  const int row = k * cin;
  for (int b = 0; b < s.batch; ++b) {
    for (int y = 0; y < oh; ++y) {
      for (int x = 0; x < ow; ++x) {
        const size_t o = ((static_cast<size_t>(b) * oh + y) * ow + x) * s.out_channels;
        for (int co = 0; co < s.out_channels; ++co) {
          float acc = 0.f;
          for (int ky = 0; ky < k; ++ky) {
            const int iy = y * s.stride - s.pad + ky;
            for (int c0 = 0; c0 < row; c0 += kF16ConvChunk) {
              uint16_t chunk = 0;  // +0
              for (int j = c0; j < std::min(row, c0 + kF16ConvChunk); ++j) {
                const int kx = j / cin, ci = j % cin, ix = x * s.stride - s.pad + kx;
                const bool inside = iy >= 0 && iy < s.in_height && ix >= 0 && ix < s.in_width;
                const uint16_t v =
                    inside
                        ? in[((static_cast<size_t>(b) * s.in_height + iy) * s.in_width + ix) * cin +
                             ci]
                        : 0;
                chunk = FmaHalf(weight[ConvWeightIndex(s, co, ci, ky, kx)], v, chunk);
              }
              acc += HalfToFloat(chunk);
            }
          }
          if (e.bias) acc += e.bias[co];
          if (e.residual) acc += e.residual[o + co];
          out[o + co] = (e.relu && acc < 0.f) ? 0.f : acc;
        }
      }
    }
  }
}

}  // namespace hydra::ref
