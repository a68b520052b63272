// The kernel table's quantize_pixels: NHWC floats -> uint8 with each pixel's
// channels padded to a multiple of 4 (zeros), rounded like QuantizeU8.
#include <algorithm>

#include "kernels/fast/gemm_u8s8.h"
#include "kernels/fast/simd.h"

namespace hydra::fast {
namespace {

__attribute__((always_inline)) inline void QuantizeBody(int channels, int c4, const float* in,
                                                        float inv, size_t p0, size_t p1,
                                                        uint8_t* in_q) {
  for (size_t i = p0; i < p1; ++i) {
    const float* x = in + i * channels;
    uint8_t* q = in_q + i * c4;
    for (int c = 0; c < channels; ++c)
      q[c] = static_cast<uint8_t>(static_cast<int>(std::clamp(x[c] * inv, 0.f, 255.f) + 0.5f));
    for (int c = channels; c < c4; ++c) q[c] = 0;
  }
}

HYDRA_ISA_VARIANTS(void, Quantize, QuantizeBody,
                   (int channels, int c4, const float* in, float inv, size_t p0, size_t p1,
                    uint8_t* in_q),
                   (channels, c4, in, inv, p0, p1, in_q))

}  // namespace

QuantizePixelsFn QuantizePixelsFor(CpuLevel level) { return QuantizeFor(level); }

}  // namespace hydra::fast
