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

FmaLoop SelectFmaLoop() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512) return {ChainsAvx512, 2.0 * kChains * 16};
  if (Cpu().avx2_fma) return {ChainsAvx2, 2.0 * kChains * 8};
#endif
  return {ChainsBaseline, 2.0 * kChains * 4};
}

}  // namespace hydra::fast
