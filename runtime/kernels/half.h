// IEEE 754 half <-> float / double, portable: widening is exact for every
// half (incl. subnormals); narrowing rounds to nearest, ties to even, with
// overflow to Inf, like the hardware conversions (F16C, aarch64 FCVT).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace hydra {

inline float HalfToFloat(uint16_t h) {
  const uint32_t sign = uint32_t{h & 0x8000u} << 16;
  uint32_t exp = (h >> 10) & 0x1F, mant = h & 0x3FF, bits;
  if (exp == 0x1F) {
    bits = sign | 0x7F800000u | (mant << 13);  // Inf / NaN
  } else if (exp != 0) {
    bits = sign | ((exp + 112) << 23) | (mant << 13);
  } else if (mant == 0) {
    bits = sign;  // zero
  } else {        // subnormal: normalize
    exp = 113;
    while (!(mant & 0x400)) {
      mant <<= 1;
      --exp;
    }
    bits = sign | (exp << 23) | ((mant & 0x3FF) << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

// x rounded to the nearest half (ties to even) in one rounding: x is not
// rounded to float first (a double that lies just off a half midpoint could
// land on it).
inline uint16_t DoubleToHalf(double x) {
  uint64_t bits;
  std::memcpy(&bits, &x, 8);
  const uint16_t sign = static_cast<uint16_t>(bits >> 48) & 0x8000u;
  const uint64_t a = bits & 0x7FFFFFFFFFFFFFFFull;
  if (a > 0x7FF0000000000000ull) return sign | 0x7E00u;   // NaN
  if (a >= 0x40EFFE0000000000ull) return sign | 0x7C00u;  // >= 65520 (or Inf): Inf
  if (a < 0x3F10000000000000ull) {                        // < 2^-14: a multiple of 2^-24
    // Exact scaling by 2^24, then nearbyint (ties to even); 1024 is the smallest normal's
    // encoding, so a carry out of the subnormals is right too.
    return sign | static_cast<uint16_t>(std::nearbyint(std::fabs(x) * 0x1p24));
  }
  // Normal: keep 10 of the 52 mantissa bits, ties to even; a carry moves into the
  // exponent, as it should. Rebias the exponent from 1023 to 15.
  const uint64_t rounded = a + 0x1FFFFFFFFFFull + ((a >> 42) & 1u);
  return sign | static_cast<uint16_t>((rounded >> 42) - (uint64_t{1008} << 10));
}

inline uint16_t FloatToHalf(float x) { return DoubleToHalf(x); }  // float -> double is exact

// round_to_half(a * b + c) with one rounding: the fused multiply-add of
// half-precision hardware (aarch64 FMLA on half vectors). The product of two
// halves (11-bit significands) is exact in double; the sum is rounded once to
// 53 bits, and can be inexact only when the product lies more than 30 bits
// below the sum's leading bit, far from any half midpoint, so rounding that
// double to half gives the exactly rounded result.
inline uint16_t FmaHalf(uint16_t a, uint16_t b, uint16_t c) {
  return DoubleToHalf(static_cast<double>(HalfToFloat(a)) * HalfToFloat(b) + HalfToFloat(c));
}

}  // namespace hydra
