#include "kernels/quantize.h"

#include <algorithm>
#include <cmath>

#include "kernels/fast/simd.h"

// Rounding is half away from zero, written so the loops vectorize.
namespace hydra {
namespace {

inline float RoundS8(float x, float inv) {
  const float v = std::clamp(x * inv, -127.f, 127.f);
  return static_cast<float>(static_cast<int>(v + (v >= 0.f ? 0.5f : -0.5f)));
}

// Four SSE-sized accumulators: on the x86 baseline a wider vector type is
// split into scalars and spilled (10x slower on a 1 MiB activation).
__attribute__((always_inline)) inline float MaxBody(size_t n, const float* x) {
  constexpr int kAccumulators = 4, kStep = kAccumulators * fast::kLanes<fast::V4>;
  fast::V4 v[kAccumulators] = {};
  size_t i = 0;
  for (; i + kStep <= n; i += kStep)
    for (int a = 0; a < kAccumulators; ++a) {
      const fast::V4 y = fast::LoadVec<fast::V4>(x + i + a * fast::kLanes<fast::V4>);
      v[a] = v[a] < y ? y : v[a];  // std::max lane by lane
    }
  float m = 0.f;
  for (int a = 0; a < kAccumulators; ++a)
    for (int l = 0; l < fast::kLanes<fast::V4>; ++l) m = std::max(m, v[a][l]);
  for (; i < n; ++i) m = std::max(m, x[i]);
  return m;
}

}  // namespace

// The maximum is the same whatever the vector width, so one portable
// version serves every CPU level (reference and fast paths alike).
float MaxOf(size_t n, const float* x) { return MaxBody(n, x); }

float U8Scale(size_t n, const float* x) { return U8ScaleOfMax(MaxOf(n, x)); }

namespace {

// Clamped as MAXPS / MINPS do (NaN to 0), so vector versions match bitwise.
template <typename T>
void QuantizeU8Into(size_t n, const float* x, float scale, T* q) {
  const float inv = 1.f / scale;
  for (size_t i = 0; i < n; ++i) {
    float v = x[i] * inv;
    v = v > 0.f ? v : 0.f;
    v = v < 255.f ? v : 255.f;
    q[i] = static_cast<T>(static_cast<int>(v + 0.5f));
  }
}

}  // namespace

void QuantizeU8(size_t n, const float* x, float scale, uint8_t* q) {
  QuantizeU8Into(n, x, scale, q);
}

void QuantizeU8(size_t n, const float* x, float scale, int16_t* q) {
  QuantizeU8Into(n, x, scale, q);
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
