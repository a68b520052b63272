// The bf16 compute conv's arithmetic (kernels/conv2d_bf16.h) in portable
// scalar code: each kernel row gathered with its padding taps as zeros, then
// its value pairs stepped as VDPBF16PS lanes (DotBf16Pair) or BFDOT lanes
// (BfdotPair).
#include "kernels/bfloat16.h"
#include "kernels/bfloat16_arm.h"
#include "kernels/conv2d.h"
#include "kernels/conv2d_bf16.h"
#include "kernels/packing/weight_packing.h"

namespace hydra::ref {

void RoundToBf16(size_t n, const float* in, uint16_t* out) {
  for (size_t i = 0; i < n; ++i) out[i] = FloatToBf16(in[i]);
}

namespace {

template <float (*kPair)(float, const uint16_t*, const uint16_t*)>
void Conv2dBf16With(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
                    const ConvEpilogue& e, float* out) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel, cin = s.in_channels;
  const int row = k * cin, pairs = ConvRowPairs(s);
  uint16_t x[fast::kDirectConvMaxRow + 1], w[fast::kDirectConvMaxRow + 1];
  x[row] = w[row] = 0;  // the odd row's appended zero pair element
  for (int b = 0; b < s.batch; ++b) {
    for (int y = 0; y < oh; ++y) {
      for (int xo = 0; xo < ow; ++xo) {
        const size_t o = ((static_cast<size_t>(b) * oh + y) * ow + xo) * s.out_channels;
        for (int co = 0; co < s.out_channels; ++co) {
          float acc = 0.f;
          for (int ky = 0; ky < k; ++ky) {
            const int iy = y * s.stride - s.pad + ky;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = xo * s.stride - s.pad + kx;
              const bool inside = iy >= 0 && iy < s.in_height && ix >= 0 && ix < s.in_width;
              const uint16_t* pixel =
                  inside
                      ? in + ((static_cast<size_t>(b) * s.in_height + iy) * s.in_width + ix) * cin
                      : nullptr;
              for (int ci = 0; ci < cin; ++ci) {
                x[kx * cin + ci] = inside ? pixel[ci] : uint16_t{0};
                w[kx * cin + ci] = weight[OihwIndex(s, co, ci, ky, kx)];
              }
            }
            for (int j = 0; j < pairs; ++j) acc = kPair(acc, x + 2 * j, w + 2 * j);
          }
          out[o + co] = e.Apply(acc, co, o + co);
        }
      }
    }
  }
}

}  // namespace

void Conv2dBf16(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
                const ConvEpilogue& e, float* out, Bf16Dot dot) {
  if (dot == Bf16Dot::kBfdot) return Conv2dBf16With<BfdotPair>(s, in, weight, e, out);
  Conv2dBf16With<DotBf16Pair>(s, in, weight, e, out);
}

}  // namespace hydra::ref
