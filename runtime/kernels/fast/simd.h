// Portable float vectors (GCC vector extensions) and their loads, stores and
// sums: V16 is one zmm on AVX-512, two ymm on AVX2, four q registers on NEON;
// V8 and V4 match a ymm / a q or xmm register. HYDRA_ISA_VARIANTS compiles a
// kernel body once per x86 ISA level for the kernel table.
#pragma once

#include <cstring>

#include "kernels/kernel_table.h"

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

// Compiles `body(args)` (an always_inline function) once per x86 ISA as
// name##Avx512, name##Avx2 and name##Baseline, and defines
// `name##For(level)`, the variant a KernelTable of that level holds.
#if defined(__x86_64__) && defined(__GNUC__)
#define HYDRA_ISA_VARIANTS(ret, name, body, params, args)                                   \
  __attribute__((target("avx512f,avx512bw,avx512vl,fma"))) static ret name##Avx512 params { \
    return body args;                                                                       \
  }                                                                                         \
  __attribute__((target("avx2,fma"))) static ret name##Avx2 params { return body args; }    \
  static ret name##Baseline params { return body args; }                                    \
  static auto name##For(::hydra::CpuLevel level) {                                          \
    return ::hydra::HasAvx512(level) ? name##Avx512                                         \
           : ::hydra::HasAvx2(level) ? name##Avx2                                           \
                                     : name##Baseline;                                      \
  }
#else
#define HYDRA_ISA_VARIANTS(ret, name, body, params, args) \
  static ret name##Baseline params { return body args; }  \
  static auto name##For(::hydra::CpuLevel) { return name##Baseline; }
#endif
namespace hydra::fast {
// The name of the variant name##For(level) picks.
inline const char* IsaVariantName(CpuLevel level) {
#if defined(__x86_64__) && defined(__GNUC__)
  return HasAvx512(level) ? "avx512" : HasAvx2(level) ? "avx2" : "portable";
#else
  (void)level;
  return "portable";
#endif
}
}  // namespace hydra::fast
