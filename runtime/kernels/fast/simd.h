// Portable float vectors (GCC vector extensions) and their loads, stores and
// sums: V16 is one zmm on AVX-512, two ymm on AVX2, four q registers on NEON;
// V8 and V4 match a ymm / a q or xmm register. HYDRA_ISA_DISPATCH compiles a
// kernel body once per x86 ISA level and calls the best one the CPU supports.
#pragma once

#include <cstring>

#include "kernels/fast/cpu_features.h"

namespace hydra::fast {

typedef float V4 __attribute__((vector_size(16)));
typedef float V8 __attribute__((vector_size(32)));
typedef float V16 __attribute__((vector_size(64)));

template <typename V>
constexpr int kLanes = sizeof(V) / sizeof(float);

template <typename V>
inline V LoadVec(const float* p) {
  V v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
// Loads n < lanes floats, zero-filling the rest.
template <typename V>
inline V LoadPartialVec(const float* p, int n) {
  V v = {};
  std::memcpy(&v, p, sizeof(float) * n);
  return v;
}
template <typename V>
inline void StoreVec(float* p, V v) {
  std::memcpy(p, &v, sizeof(v));
}
// Lanes summed in lane order.
template <typename V>
inline float SumVec(V v) {
  float s = 0.f;
  for (int i = 0; i < kLanes<V>; ++i) s += v[i];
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
