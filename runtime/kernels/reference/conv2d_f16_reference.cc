// The f16 compute conv's arithmetic (kernels.h), emulated exactly with
// portable scalar code: half rounding of every fused step (FmaHalf), padding
// taps as zero values, chunks of kF16ConvChunk values per kernel row.
#include "kernels/conv2d_f16.h"
#include "kernels/half.h"
#include "kernels/packing/weight_packing.h"

namespace hydra::ref {

void RoundToHalf(size_t n, const float* in, uint16_t* out) {
  for (size_t i = 0; i < n; ++i) out[i] = FloatToHalf(in[i]);
}

void Conv2dF16(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
               const ConvEpilogue& e, float* out) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel, cin = s.in_channels;
  for (int b = 0; b < s.batch; ++b) {
    for (int y = 0; y < oh; ++y) {
      for (int x = 0; x < ow; ++x) {
        const size_t o = ((static_cast<size_t>(b) * oh + y) * ow + x) * s.out_channels;
        for (int co = 0; co < s.out_channels; ++co) {
          float acc = 0.f;
          for (int ky = 0; ky < k; ++ky) {
            const int iy = y * s.stride - s.pad + ky;
            uint16_t chunk = 0;  // +0
            int n = 0;           // values in the chunk so far
            for (int kx = 0; kx < k; ++kx) {
              const int ix = x * s.stride - s.pad + kx;
              const uint16_t* pixel =
                  iy >= 0 && iy < s.in_height && ix >= 0 && ix < s.in_width
                      ? in + ((static_cast<size_t>(b) * s.in_height + iy) * s.in_width + ix) * cin
                      : nullptr;  // padding: zeros
              for (int ci = 0; ci < cin; ++ci) {
                const uint16_t v = pixel ? pixel[ci] : uint16_t{0};
                chunk = FmaHalf(weight[OihwIndex(s, co, ci, ky, kx)], v, chunk);
                if (++n == kF16ConvChunk) {
                  acc += HalfToFloat(chunk);
                  chunk = 0;
                  n = 0;
                }
              }
            }
            if (n > 0) acc += HalfToFloat(chunk);
          }
          out[o + co] = e.Apply(acc, co, o + co);
        }
      }
    }
  }
}

}  // namespace hydra::ref
