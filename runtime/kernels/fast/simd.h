// Portable 16-float vectors (GCC vector extensions): one zmm on AVX-512, two
// ymm on AVX2, four q registers on NEON. HYDRA_ISA_DISPATCH compiles a kernel
// body once per x86 ISA level and calls the best one the CPU supports.
#pragma once

#include <cstring>

#include "kernels/fast/cpu_features.h"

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

// Defines `ret name(params)` calling `body(args)` (an always_inline
// function) compiled for AVX-512, AVX2+FMA or the baseline, chosen by CPU
// features on first use (no allocation, no lock after the first call).
#if defined(__x86_64__) && defined(__GNUC__)
#define HYDRA_ISA_DISPATCH(ret, name, body, params, args)                                   \
  __attribute__((target("avx512f,avx512bw,avx512vl,fma"))) static ret name##Avx512 params { \
    return body args;                                                                       \
  }                                                                                         \
  __attribute__((target("avx2,fma"))) static ret name##Avx2 params { return body args; }    \
  static ret name##Baseline params { return body args; }                                    \
  ret name params {                                                                         \
    static ret(*const impl) params = ::hydra::fast::Cpu().avx512     ? name##Avx512         \
                                     : ::hydra::fast::Cpu().avx2_fma ? name##Avx2           \
                                                                     : name##Baseline;      \
    return impl args;                                                                       \
  }
#else
#define HYDRA_ISA_DISPATCH(ret, name, body, params, args) \
  ret name params { return body args; }
#endif
