// Portable 16-float vectors (GCC vector extensions): one zmm on AVX-512, two
// ymm on AVX2, four q registers on NEON. HYDRA_MULTIVERSION compiles a
// function once per x86 ISA level and picks one at load time from CPU features.
#pragma once

#include <cstring>

namespace hydra::fast {

typedef float V16 __attribute__((vector_size(64)));

inline V16 LoadV16(const float* p) {
  V16 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
inline void StoreV16(float* p, V16 v) { std::memcpy(p, &v, sizeof(v)); }
// Loads n < 16 floats, zero-filling the rest.
inline V16 LoadPartialV16(const float* p, int n) {
  V16 v = {};
  std::memcpy(&v, p, sizeof(float) * n);
  return v;
}
inline float SumV16(V16 v) {
  float s = 0.f;
  for (int i = 0; i < 16; ++i) s += v[i];
  return s;
}

}  // namespace hydra::fast

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define HYDRA_MULTIVERSION \
  __attribute__((target_clones("arch=skylake-avx512", "arch=haswell", "default")))
#else
#define HYDRA_MULTIVERSION
#endif
