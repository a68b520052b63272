#include "kernels/fast/cpu_features.h"

#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#endif
#if defined(__aarch64__) && defined(__linux__)
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

namespace hydra::fast {
namespace {

#if defined(__x86_64__) && defined(__GNUC__)
// F16C from CPUID leaf 1 (clang's __builtin_cpu_supports does not know it).
bool HasF16c() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  return __get_cpuid(1, &a, &b, &c, &d) && (c & bit_F16C) != 0;
}
#endif

CpuFeatures Detect() {
  CpuFeatures f;
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  f.avx2_fma = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && HasF16c();
  f.avx512 = f.avx2_fma && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  f.avx512_vnni = f.avx512 && __builtin_cpu_supports("avx512vnni");
#elif defined(__aarch64__) && defined(__linux__)
  const unsigned long hwcap = getauxval(AT_HWCAP);
  f.dotprod = (hwcap & HWCAP_ASIMDDP) != 0;
  f.fp16 = (hwcap & HWCAP_FPHP) != 0 && (hwcap & HWCAP_ASIMDHP) != 0;
#endif
  return f;
}

// Levels in increasing order; a cap keeps the features up to its level.
CpuFeatures Capped(CpuFeatures f, const char* cap) {
  if (cap == nullptr || *cap == '\0') return f;
  const int level = std::strcmp(cap, "avx2") == 0         ? 1
                    : std::strcmp(cap, "avx512") == 0     ? 2
                    : std::strcmp(cap, "avx512vnni") == 0 ? 3
                    : std::strcmp(cap, "dotprod") == 0    ? 3
                    : std::strcmp(cap, "fp16") == 0       ? 4
                                                          : 0;
  f.avx2_fma = f.avx2_fma && level >= 1;
  f.avx512 = f.avx512 && level >= 2;
  f.avx512_vnni = f.avx512_vnni && level >= 3;
  f.dotprod = f.dotprod && level >= 3;
  f.fp16 = f.fp16 && level >= 4;
  return f;
}

CpuFeatures Resolve() {
  CpuFeatures f = Capped(Detect(), std::getenv("HYDRA_CPU"));
  f.name = f.avx512_vnni ? "avx512vnni"
           : f.avx512    ? "avx512"
           : f.avx2_fma  ? "avx2"
           : f.fp16      ? "fp16"
           : f.dotprod   ? "dotprod"
                         : "baseline";
  return f;
}

}  // namespace

const CpuFeatures& Cpu() {
  static const CpuFeatures features = Resolve();
  return features;
}

}  // namespace hydra::fast
