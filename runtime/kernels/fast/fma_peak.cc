// The instruction roofline for fp32: independent multiply-add chains on the
// machine's vector width, enough of them to cover the FMA latency.
#include "kernels/fast/fma_peak.h"

#include "kernels/fast/simd.h"

namespace hydra::fast {
namespace {

constexpr int kChains = 12;

template <typename V>
__attribute__((always_inline)) inline float Chains(long iterations) {
  V acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = V{} + 0.001f * i;
  const V b = V{} + 0.999f, c = V{} + 0.0001f;
  for (long n = 0; n < iterations; ++n)
    for (int i = 0; i < kChains; ++i) acc[i] = acc[i] * b + c;
  V sum = {};
  for (int i = 0; i < kChains; ++i) sum += acc[i];
  return SumVec(sum);
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f,fma"))) float ChainsAvx512(long n) { return Chains<V16>(n); }
__attribute__((target("avx2,fma"))) float ChainsAvx2(long n) { return Chains<V8>(n); }
#endif
float ChainsBaseline(long n) { return Chains<V4>(n); }

}  // namespace

}  // namespace hydra::fast

namespace hydra {

void InitFmaPeak([[maybe_unused]] CpuLevel level, KernelTable* t) {
  t->fma_chains = fast::ChainsBaseline;
  t->fma_lanes = 4;
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx512(level)) {
    t->fma_chains = fast::ChainsAvx512;
    t->fma_lanes = 16;
  } else if (HasAvx2(level)) {
    t->fma_chains = fast::ChainsAvx2;
    t->fma_lanes = 8;
  }
#endif
}

double FmaFlopsPerIteration(const KernelTable& t) { return 2.0 * fast::kChains * t.fma_lanes; }

}  // namespace hydra
