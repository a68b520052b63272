// Rng: the sim's seeded random stream, the same numbers on every platform
// (std::mt19937_64 is fully specified; the distributions are written here,
// since the standard library's are not).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace hydra::sim {

// SplitMix64: decorrelates seeds (seed, seed + 1, ...) and derives streams.
inline uint64_t MixSeed(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) : engine_(MixSeed(seed)) {}

  double Unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Unit(); }
  bool Chance(double p) { return Unit() < p; }
  double Sign() { return Chance(0.5) ? 1.0 : -1.0; }
  // Box-Muller, two draws per call.
  double Normal(double mean, double std) {
    const double u1 = 1.0 - Unit();  // (0, 1]
    const double u2 = Unit();
    return mean + std * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace hydra::sim
