// The aarch64 BFDOT step (kernels/bfloat16_arm.h) on values where its
// roundings show, and the BFDOT kernel against it on such values.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "bf16_packing.h"
#include "cpu_levels.h"
#include "kernels/bfloat16_arm.h"
#include "kernels/conv2d_bf16.h"
#include "kernels/packing/weight_packing.h"

namespace hydra {
namespace {

uint16_t Bf(float x) { return FloatToBf16(x); }

float Step(float acc, float a0, float a1, float b0 = 1.f, float b1 = 1.f) {
  const uint16_t a[] = {Bf(a0), Bf(a1)}, b[] = {Bf(b0), Bf(b1)};
  return BfdotPair(acc, a, b);
}

uint32_t BitsOf(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

TEST(Bfdot, StepRoundsEachStepToOdd) {
  const float ulp = std::ldexp(1.f, -23), half_ulp = std::ldexp(1.f, -24);
  EXPECT_EQ(Step(1.f, 1.f, 1.f), 3.f);  // exact stays exact
  // 1 + half an ulp: truncated to 1, then bit 0 set (nearest even would give 1).
  EXPECT_EQ(Step(1.f, half_ulp, 0.f), 1.f + ulp);
  // Truncation is toward zero: -1 - half an ulp is -(1 + ulp), 1 + 3 half
  // ulps (nearest even: 1 + 2 ulp) is 1 + ulp.
  EXPECT_EQ(Step(-1.f, -half_ulp, 0.f), -(1.f + ulp));
  EXPECT_EQ(Step(1.f + ulp, half_ulp, 0.f), 1.f + ulp);
  // The pair's sum is rounded before it is added: 1 + 2^-30 becomes 1 + ulp,
  // so -1 + (1 + 2^-30) gives ulp, not 2^-30.
  EXPECT_EQ(Step(-1.f, 1.f, std::ldexp(1.f, -30)), ulp);
}

TEST(Bfdot, StepFlushesDenormalsAndTinyResults) {
  // A tiny product is flushed before the sums: 1 + 0 stays 1 (unflushed, 1 + 2^-127 would be 1 +
  // ulp).
  EXPECT_EQ(Step(1.f, std::ldexp(1.f, -63), 0.f, std::ldexp(1.f, -64)), 1.f);
  // A denormal accumulator reads as zero.
  EXPECT_EQ(Step(std::ldexp(1.f, -130), 0.f, 0.f), 0.f);
  // 2^-125 - 1.5 * 2^-126 = 2^-127 is tiny: flushed to zero.
  EXPECT_EQ(Step(std::ldexp(1.f, -125), -1.5f * std::ldexp(1.f, -126), 0.f), 0.f);
  // A denormal bf16 input reads as zero.
  const uint16_t a[] = {0x0001, 0}, b[] = {Bf(0x1p100f), 0};
  EXPECT_EQ(BfdotPair(0.f, a, b), 0.f);
}

TEST(Bfdot, StepOverflowsToInfinityAndGivesTheDefaultNan) {
  EXPECT_EQ(Step(FLT_MAX, 0x1p127f, 0.f), INFINITY);
  // Past FLT_MAX but below 2^128, round-to-odd truncates to FLT_MAX (nearest even: Inf).
  EXPECT_EQ(Step(FLT_MAX, 0x1p103f, 0.f), FLT_MAX);
  EXPECT_EQ(Step(-FLT_MAX, -0x1p103f, 0.f), -FLT_MAX);
  EXPECT_EQ(BitsOf(Step(0.f, INFINITY, 0.f, 0.f)), 0x7FC00000u);  // Inf x 0
  EXPECT_EQ(BitsOf(Step(0.f, -NAN, 1.f)), 0x7FC00000u);
}

// A 1x1 conv over 4 channels (2 pairs): each output is BfdotPair(BfdotPair(0,
// x01, w01), x23, w23), so the pixels below put each rounding case to the
// kernel, against weights of 1, -1, 2^-60, 2^100 and mixed ones per channel.
// Over 6, 5, 3, 2 or 1 channels the row ends inside BFMMLA's quad: a last
// pair ending in a zero, or one lone pair (a BFDOT step). With 5 or 6, the
// last pixel's lone pair flushes a tiny negative sum to -0 (one more, zero,
// step would make it +0).
TEST(Bfdot, KernelMatchesTheStepOnEdgeValues) {
  HYDRA_KERNELS_OR_SKIP(CpuLevel::kArmv86);
  const float tiny = std::ldexp(1.f, -63), half_ulp = std::ldexp(1.f, -24);
  const std::vector<std::vector<float>> pixels = {
      {1.f, 0.f, half_ulp, 0.f, 0.5f, -0.25f},
      {-1.f, 0.f, -half_ulp, 0.f, 2.f, 0.f},
      {-1.f, 0.f, 1.f, 0x1p-30f, 0.f, 1.f},
      {1.f, 0.f, tiny, tiny, tiny, tiny},
      {0x1p-125f, 0.f, -0x1.8p-126f, 0.f, 0.f, 0.f},
      {0x1p127f, 0x1p127f, 0x1p127f, 0.f, 0x1p127f, 1.f},
      {3.f, -3.f, 1e-3f, -7.f, 5.f, -5.f},
      {1.f, 1e-10f, -1.f, 1e-10f, 1.f, -1.f},
      {INFINITY, 0.f, 1.f, 1.f, 0.f, 0.f},
      {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f},
      {0x1p-125f, 0.f, 0.f, 0.f, -0x1.4p-125f, 0.f}};
  const float scales[] = {1.f, -1.f, 0x1p-60f, 0x1p100f};
  for (int cin = 6; cin >= 1; --cin) {
    SCOPED_TRACE(std::to_string(cin) + " channels");
    const ConvShape s = ConvShape{}
                            .InChannels(cin)
                            .InSize(1, static_cast<int>(pixels.size()))
                            .OutChannels(kConvBlock)
                            .Kernel(1);
    std::vector<uint16_t> in, w(static_cast<size_t>(kConvBlock) * cin);
    for (const auto& p : pixels)
      for (int c = 0; c < cin; ++c) in.push_back(Bf(p[c]));
    for (int o = 0; o < kConvBlock; ++o)
      for (int c = 0; c < cin; ++c)  // channel o: scale o % 4, the pairs' signs by o / 4's bits
        w[o * cin + c] =
            Bf(scales[o % 4] * (((o / 4) >> (c / 2)) & 1 ? -1.f : 1.f) * (c % 2 ? 0.5f : 1.f));
    std::vector<float> want(pixels.size() * kConvBlock), got(want.size(), 0.f);
    ref::Conv2dBf16(s, in.data(), w.data(), ConvEpilogue{}, want.data(), Bf16Dot::kBfdot);
    kernels.conv_bf16(s, in.data(), PackedBf16(kernels, s, w).data(), ConvEpilogue{}, 0,
                      s.out_columns(), 0, 1, got.data());
    for (size_t i = 0; i < want.size(); ++i)
      EXPECT_EQ(BitsOf(got[i]), BitsOf(want[i]))
          << "pixel " << i / kConvBlock << " channel " << i % kConvBlock << ": " << got[i] << " vs "
          << want[i];
  }
}

}  // namespace
}  // namespace hydra
