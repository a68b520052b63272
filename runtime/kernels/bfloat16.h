// bfloat16 (the top 16 bits of an IEEE float) and one step of the AVX512_BF16
// dot product VDPBF16PS, portable. The step follows the instruction's
// pseudocode in Intel's Architecture Instruction Set Extensions Programming
// Reference (VDPBF16PS, "FP32 FMA with daz in, ftz out and RNE rounding"):
// per fp32 lane, srcdest += a[2i+1] * b[2i+1], then srcdest += a[2i] * b[2i],
// each a fused multiply-add rounded once to nearest even; denormal inputs
// (the accumulator and every bf16 value) are read as zero, a result that is
// tiny after rounding (|r| < 2^-126) is flushed to zero; MXCSR plays no part.
// The same was probed on this Zen 5 (odd element first, RNE per step, DAZ,
// tininess after rounding).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace hydra {

inline float Bf16ToFloat(uint16_t b) {
  const uint32_t bits = uint32_t{b} << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

// x rounded to the nearest bf16, ties to even (denormals kept, NaN stays NaN).
// Branch-free, so loops of it vectorize.
inline uint16_t FloatToBf16(float x) {
  uint32_t u;
  std::memcpy(&u, &x, 4);
  const bool nan = (u & 0x7FFFFFFFu) > 0x7F800000u;  // kept NaN (quiet), not rounded to Inf
  return static_cast<uint16_t>(nan ? (u >> 16) | 0x40u : (u + 0x7FFFu + ((u >> 16) & 1u)) >> 16);
}

// Denormals read as zero (of their sign), as the instruction reads its inputs.
inline float DenormalAsZero(float x) {
  return std::fabs(x) < 0x1p-126f ? std::copysign(0.f, x) : x;
}

// acc + a * b as one VDPBF16PS FMA: DAZ inputs, one RNE rounding, FTZ output.
// a * b is exact (8-bit significands), so the rounding is fma's; only results
// near the flush boundary are rounded again with the exponent shifted by 64,
// where the significand keeps 24 bits (the unbounded-exponent rounding the
// tininess test reads). Such results come from operands below 2^-60 only
// (larger ones cancel to 0 or to at least 2^-84), so the shift cannot overflow.
inline float DotBf16Step(float acc, uint16_t a, uint16_t b) {
  const float x = DenormalAsZero(Bf16ToFloat(a)), y = DenormalAsZero(Bf16ToFloat(b));
  const float c = DenormalAsZero(acc);
  const float r = std::fma(x, y, c);
  if (r == 0.f || std::fabs(r) >= 0x1p-100f) return r;
  const float scaled = std::fma(x * 0x1p32f, y * 0x1p32f, c * 0x1p64f);
  return std::fabs(scaled) < 0x1p-62f ? std::copysign(0.f, scaled) : scaled * 0x1p-64f;
}

// One lane of VDPBF16PS: the odd element's product first, then the even's.
inline float DotBf16Pair(float acc, const uint16_t* a, const uint16_t* b) {
  return DotBf16Step(DotBf16Step(acc, a[1], b[1]), a[0], b[0]);
}

}  // namespace hydra
