#include "kernels/kernel_table.h"

#include <array>

#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#endif
#if defined(__aarch64__) && defined(__linux__)
#include <asm/hwcap.h>
#include <sys/auxv.h>
#ifndef HWCAP2_I8MM
#define HWCAP2_I8MM (1 << 13)
#endif
#ifndef HWCAP2_BF16
#define HWCAP2_BF16 (1 << 14)
#endif
#endif

namespace hydra {
namespace {

// In enum order: KernelsFor indexes its tables by the enum's value.
constexpr std::array<CpuLevel, 9> kAll = {
    CpuLevel::kBaseline,   CpuLevel::kAvx2,    CpuLevel::kAvx512,
    CpuLevel::kAvx512Vnni, CpuLevel::kDotprod, CpuLevel::kFp16,
    CpuLevel::kAvx512Bf16, CpuLevel::kAvxVnni, CpuLevel::kArmv86};

#if defined(__x86_64__) && defined(__GNUC__)
// F16C from CPUID leaf 1 (clang's __builtin_cpu_supports does not know it).
bool HasF16c() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  return __get_cpuid(1, &a, &b, &c, &d) && (c & bit_F16C) != 0;
}

// AVX512_BF16 from CPUID leaf 7 subleaf 1, EAX bit 5 (GCC 12's
// __builtin_cpu_supports does not know it).
bool HasAvx512Bf16Cpuid() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  return __get_cpuid_count(7, 1, &a, &b, &c, &d) && (a & (1u << 5)) != 0;
}

// AVX-VNNI (VEX-encoded VPDPBUSD) from CPUID leaf 7 subleaf 1, EAX bit 4.
bool HasAvxVnniCpuid() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  return __get_cpuid_count(7, 1, &a, &b, &c, &d) && (a & (1u << 4)) != 0;
}
#endif

// The CPU has AVX2 + FMA + F16C and AVX-VNNI (the avxvnni level's kernels).
bool CpuHasAvxVnni() {
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                          HasF16c() && HasAvxVnniCpuid();
  return has;
#else
  return false;
#endif
}

CpuLevel Detect() {
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && HasF16c();
  const bool avx512 = avx2 && __builtin_cpu_supports("avx512f") &&
                      __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  const bool vnni = avx512 && __builtin_cpu_supports("avx512vnni");
  if (vnni && HasAvx512Bf16Cpuid()) return CpuLevel::kAvx512Bf16;
  if (vnni) return CpuLevel::kAvx512Vnni;
  if (avx512) return CpuLevel::kAvx512;
  if (CpuHasAvxVnni()) return CpuLevel::kAvxVnni;
  if (avx2) return CpuLevel::kAvx2;
#elif defined(__aarch64__) && defined(__linux__)
  const unsigned long hwcap = getauxval(AT_HWCAP);
  const unsigned long hwcap2 = getauxval(AT_HWCAP2);
  const bool dotprod = (hwcap & HWCAP_ASIMDDP) != 0;
  const bool fp16 = dotprod && (hwcap & HWCAP_FPHP) != 0 && (hwcap & HWCAP_ASIMDHP) != 0;
  if (fp16 && (hwcap2 & HWCAP2_BF16) != 0 && (hwcap2 & HWCAP2_I8MM) != 0) return CpuLevel::kArmv86;
  if (fp16) return CpuLevel::kFp16;
  if (dotprod) return CpuLevel::kDotprod;
#endif
  return CpuLevel::kBaseline;
}

// Position of `level` in ArchLevels(), or -1 on the other architecture.
int Rank(CpuLevel level) {
  const std::vector<CpuLevel>& levels = ArchLevels();
  for (size_t i = 0; i < levels.size(); ++i)
    if (levels[i] == level) return static_cast<int>(i);
  return -1;
}

bool AtLeast(CpuLevel level, CpuLevel want) { return Rank(want) >= 0 && Rank(level) >= Rank(want); }

KernelTable Build(CpuLevel level) {
  KernelTable t;
  t.level = level;
  InitConvDirect(level, &t);
  InitConvWinograd(level, &t);
  InitConvF16(level, &t);
  InitConvBf16(level, &t);
  InitConvInt8(level, &t);
  InitLinear(level, &t);
  InitLinearF16(level, &t);
  InitLinearInt8(level, &t);
  InitSpatialSoftmax(level, &t);
  InitMaxPool(level, &t);
  InitFmaPeak(level, &t);
  return t;
}

}  // namespace

const char* CpuLevelName(CpuLevel level) {
  switch (level) {
    case CpuLevel::kBaseline:
      return "baseline";
    case CpuLevel::kAvx2:
      return "avx2";
    case CpuLevel::kAvx512:
      return "avx512";
    case CpuLevel::kAvx512Vnni:
      return "avx512vnni";
    case CpuLevel::kAvxVnni:
      return "avxvnni";
    case CpuLevel::kAvx512Bf16:
      return "avx512bf16";
    case CpuLevel::kDotprod:
      return "dotprod";
    case CpuLevel::kFp16:
      return "fp16";
    case CpuLevel::kArmv86:
      return "armv86";
  }
  return "?";
}

const std::vector<CpuLevel>& ArchLevels() {
#if defined(__aarch64__)
  static const std::vector<CpuLevel> levels = {CpuLevel::kBaseline, CpuLevel::kDotprod,
                                               CpuLevel::kFp16, CpuLevel::kArmv86};
#elif defined(__x86_64__)
  static const std::vector<CpuLevel> levels = {CpuLevel::kBaseline,   CpuLevel::kAvx2,
                                               CpuLevel::kAvxVnni,    CpuLevel::kAvx512,
                                               CpuLevel::kAvx512Vnni, CpuLevel::kAvx512Bf16};
#else
  static const std::vector<CpuLevel> levels = {CpuLevel::kBaseline};
#endif
  return levels;
}

CpuLevel DetectedCpuLevel() {
  static const CpuLevel detected = Detect();
  return detected;
}

bool CpuRuns(CpuLevel level) {
  return AtLeast(DetectedCpuLevel(), level) && (level != CpuLevel::kAvxVnni || CpuHasAvxVnni());
}

Status ResolveCpuLevel(const char* cap, CpuLevel* level) {
  *level = DetectedCpuLevel();
  if (cap == nullptr || *cap == '\0') return Status::Ok();
  std::string accepted;
  for (CpuLevel l : ArchLevels()) {
    if (cap == std::string_view(CpuLevelName(l))) {
      if (Rank(l) < Rank(*level)) *level = l;  // a cap never enables what the CPU lacks
      if (*level == CpuLevel::kAvxVnni && !CpuHasAvxVnni()) *level = CpuLevel::kAvx2;
      return Status::Ok();
    }
    accepted += std::string(accepted.empty() ? "" : " | ") + CpuLevelName(l);
  }
  return Status(StatusCode::kInvalidArgument,
                "HYDRA_CPU='" + std::string(cap) +
                    "' is not a CPU level of this build; accepted: " + accepted);
}

bool HasAvx2(CpuLevel level) { return AtLeast(level, CpuLevel::kAvx2); }
bool HasAvx512(CpuLevel level) { return AtLeast(level, CpuLevel::kAvx512); }
bool HasAvx512Vnni(CpuLevel level) { return AtLeast(level, CpuLevel::kAvx512Vnni); }
bool HasAvxVnni(CpuLevel level) { return level == CpuLevel::kAvxVnni; }
bool HasAvx512Bf16(CpuLevel level) { return AtLeast(level, CpuLevel::kAvx512Bf16); }
bool HasDotprod(CpuLevel level) { return AtLeast(level, CpuLevel::kDotprod); }
bool HasFp16(CpuLevel level) { return AtLeast(level, CpuLevel::kFp16); }
bool HasArmv86(CpuLevel level) { return AtLeast(level, CpuLevel::kArmv86); }

const KernelTable& KernelsFor(CpuLevel level) {
  static const std::array<KernelTable, kAll.size()> tables = [] {
    std::array<KernelTable, kAll.size()> all;
    for (size_t i = 0; i < kAll.size(); ++i) all[i] = Build(kAll[i]);
    return all;
  }();
  return tables[static_cast<size_t>(level)];
}

}  // namespace hydra
