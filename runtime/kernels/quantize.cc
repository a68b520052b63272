#include "kernels/quantize.h"

#include <algorithm>
#include <cmath>

// Rounding is half away from zero, written so the loops vectorize.
namespace hydra {
namespace {

inline float RoundS8(float x, float inv) {
  const float v = std::clamp(x * inv, -127.f, 127.f);
  return static_cast<float>(static_cast<int>(v + (v >= 0.f ? 0.5f : -0.5f)));
}

}  // namespace

float U8Scale(size_t n, const float* x) {
  float m = 0.f;
  for (size_t i = 0; i < n; ++i) m = std::max(m, x[i]);
  return m > 0.f ? m / 255.f : 1.f;
}

void QuantizeU8(size_t n, const float* x, float scale, uint8_t* q) {
  const float inv = 1.f / scale;
  for (size_t i = 0; i < n; ++i)
    q[i] = static_cast<uint8_t>(static_cast<int>(std::clamp(x[i] * inv, 0.f, 255.f) + 0.5f));
}

float S8Scale(size_t n, const float* x) {
  float m = 0.f;
  for (size_t i = 0; i < n; ++i) m = std::max(m, std::fabs(x[i]));
  return m > 0.f ? m / 127.f : 1.f;
}

void QuantizeS8(size_t n, const float* x, float scale, int8_t* q) {
  const float inv = 1.f / scale;
  for (size_t i = 0; i < n; ++i) q[i] = static_cast<int8_t>(RoundS8(x[i], inv));
}

void QuantizeS8Biased(size_t n, const float* x, float scale, uint8_t* q) {
  const float inv = 1.f / scale;
  for (size_t i = 0; i < n; ++i) q[i] = static_cast<uint8_t>(RoundS8(x[i], inv) + 128.f);
}

}  // namespace hydra
