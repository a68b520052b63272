// Fast kernels held to the reference kernels on odd shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "bf16_packing.h"
#include "conv_ranges.h"
#include "cpu_levels.h"
#include "kernels/bfloat16.h"
#include "kernels/conv2d.h"
#include "kernels/conv2d_bf16.h"
#include "kernels/conv2d_f16.h"
#include "kernels/conv2d_int8.h"
#include "kernels/elementwise.h"
#include "kernels/half.h"
#include "kernels/linear.h"
#include "kernels/maxpool2d.h"
#include "kernels/packing/weight_packing.h"
#include "kernels/quantize.h"
#include "kernels/spatial_softmax.h"
#include "random_floats.h"

namespace hydra {
namespace {

void ExpectClose(const std::vector<float>& a, const std::vector<float>& b, float tol) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    ASSERT_NEAR(a[i], b[i], tol * (1.f + std::fabs(b[i]))) << "element " << i;
}

TEST(CpuLevel, HydraCpuCapsTheDetectedLevelAndRefusesUnknownNames) {
  const CpuLevel best = DetectedCpuLevel();
  EXPECT_TRUE(CpuRuns(best));
  for (CpuLevel level : ArchLevels()) {
    CpuLevel got;
    ASSERT_TRUE(ResolveCpuLevel(CpuLevelName(level), &got).ok());
    // A cap never enables what the CPU lacks: one above the CPU is no cap;
    // avxvnni on an AVX-512 CPU without AVX-VNNI falls back to avx2.
    const CpuLevel want = CpuRuns(level) ? level
                          : level == CpuLevel::kAvxVnni && CpuRuns(CpuLevel::kAvx512)
                              ? CpuLevel::kAvx2
                              : best;
    EXPECT_EQ(got, want) << CpuLevelName(level);
  }
  CpuLevel got;
  ASSERT_TRUE(ResolveCpuLevel(nullptr, &got).ok());
  EXPECT_EQ(got, best);
  ASSERT_TRUE(ResolveCpuLevel("", &got).ok());
  EXPECT_EQ(got, best);
  const Status typo = ResolveCpuLevel("avx513", &got);
  ASSERT_FALSE(typo.ok());
  EXPECT_EQ(typo.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(typo.message().find("HYDRA_CPU='avx513'"), std::string::npos) << typo.message();
  for (CpuLevel level : ArchLevels())
    EXPECT_NE(typo.message().find(CpuLevelName(level)), std::string::npos) << typo.message();
}

// The aarch64 build's qemu run (-cpu max) must detect the FP16 and SDOT level.
TEST(CpuLevel, DetectsTheExpectedLevel) {
  const char* want = std::getenv("HYDRA_EXPECT_CPU");
  if (want == nullptr) GTEST_SKIP() << "HYDRA_EXPECT_CPU not set";
  EXPECT_STREQ(CpuLevelName(DetectedCpuLevel()), want);
}

TEST(KernelTable, EveryLevelFillsEveryMember) {
  for (CpuLevel level : ArchLevels()) {
    const KernelTable& k = KernelsFor(level);
    EXPECT_EQ(k.level, level);
    for (const void* fn :
         {(const void*)k.conv_taps, (const void*)k.conv_rows, (const void*)k.winograd_input,
          (const void*)k.winograd_output, (const void*)k.gemm_u8s8, (const void*)k.im2col_u8,
          (const void*)k.quantize_pixels, (const void*)k.linear_f32, (const void*)k.linear_f16,
          (const void*)k.linear_int8, (const void*)k.softmax_logits, (const void*)k.maxpool3x3s2,
          (const void*)k.fma_chains})
      EXPECT_NE(fn, nullptr) << CpuLevelName(level);
    EXPECT_EQ(k.conv_f16 != nullptr, HasFp16(level)) << CpuLevelName(level);
    EXPECT_EQ(k.conv_bf16 != nullptr, HasAvx512Bf16(level) || HasArmv86(level))
        << CpuLevelName(level);
    EXPECT_EQ(k.bf16_dot == Bf16Dot::kBfdot, HasArmv86(level)) << CpuLevelName(level);
    EXPECT_EQ(k.bf16_layout == Bf16Layout::kRowQuads, HasArmv86(level)) << CpuLevelName(level);
    EXPECT_EQ(k.int8_direct_layout == Int8DirectLayout::kOctets, HasArmv86(level))
        << CpuLevelName(level);
  }
}

struct ConvCase {
  ConvShape shape;
  bool residual, relu;
};

using LevelAndConv = std::tuple<CpuLevel, ConvCase>;

std::string LevelAndConvName(const ::testing::TestParamInfo<LevelAndConv>& info) {
  return std::string(CpuLevelName(std::get<0>(info.param))) + "_" + std::to_string(info.index);
}

// Canonical OIHW weights packed blocked, as the program builder packs them.
std::vector<float> Blocked(const ConvShape& s, const std::vector<float>& oihw) {
  std::vector<float> b(oihw.size());
  PackConvBlocked(s, oihw.data(), b.data());
  return b;
}

class ConvTest : public ::testing::TestWithParam<LevelAndConv> {};

TEST_P(ConvTest, FastMatchesReference) {
  HYDRA_KERNELS_OR_SKIP(std::get<0>(GetParam()));
  const ConvCase c = std::get<1>(GetParam());
  const ConvShape& s = c.shape;
  const size_t in_n = size_t(s.in_channels) * s.in_pixels();
  const size_t out_n = size_t(s.out_channels) * s.out_columns();
  const auto in = Random(in_n, 1);
  const auto w = Random(size_t(s.out_channels) * s.patch(), 2);
  const auto bias = Random(s.out_channels, 3);
  const auto res = Random(out_n, 4);
  ConvEpilogue e;
  e.bias = bias.data();
  e.residual = c.residual ? res.data() : nullptr;
  e.relu = c.relu;
  std::vector<float> want(out_n), got(out_n, NAN);
  ref::Conv2d(s, in.data(), w.data(), e, want.data());
  const std::vector<float> packed = Blocked(s, w);
  fast::Conv2d(kernels, s, in.data(), packed.data(), e, got.data());
  ExpectClose(got, want, 1e-4f);
  // Any split into pixel ranges x channel-block ranges gives bitwise the
  // same output.
  const int pixels = s.out_columns(), blocks = s.out_channels / kConvBlock;
  std::vector<float> pieces(out_n, NAN);
  for (auto [p0, p1] : {std::pair{0, pixels / 3}, {pixels / 3, pixels}})
    for (auto [b0, b1] : {std::pair{0, blocks / 2}, {blocks / 2, blocks}})
      fast::Conv2dRange(kernels, s, in.data(), packed.data(), e, p0, p1, b0, b1, pieces.data());
  EXPECT_EQ(pieces, got);
}

TEST(Conv, PackingRoundTripsEveryLayout) {
  const ConvShape s{5, 4, 4, 32, 3, 1, 1};
  const std::vector<float> w = Random(size_t(s.out_channels) * s.patch(), 5);
  std::vector<float> back(w.size(), NAN);
  UnpackConvBlocked(s, Blocked(s, w).data(), back.data());
  EXPECT_EQ(back, w);
  std::vector<int8_t> q(w.size()), q_back(w.size(), 99), packed(PackedConvInt8Bytes(s), 99);
  for (size_t i = 0; i < q.size(); ++i) q[i] = static_cast<int8_t>(int(i % 255) - 127);
  PackConvInt8(s, q.data(), packed.data());
  UnpackConvInt8(s, packed.data(), q_back.data());
  EXPECT_EQ(q_back, q);
  // Cin 5 -> 8: three zero padding channels after each pixel's five.
  EXPECT_EQ(packed[5], 0);
  EXPECT_EQ(packed[7], 0);
  EXPECT_EQ(packed[1], q[OihwIndex(s, 0, 1, 0, 0)]);
  const int8_t a[] = {1, 2, 3, 4}, b[] = {5, 6};
  int8_t joined[6];
  JoinRows(2, 2, a, 1, b, joined);
  EXPECT_EQ(std::vector<int>(joined, joined + 6), (std::vector<int>{1, 2, 5, 3, 4, 6}));
}

TEST(Conv, BlockedWeightIndexCoversTheTensorOnce) {
  const ConvShape s{5, 4, 4, 32, 3, 1, 1};
  std::vector<int> seen(size_t(s.out_channels) * s.patch(), 0);
  for (int o = 0; o < s.out_channels; ++o)
    for (int i = 0; i < s.in_channels; ++i)
      for (int ky = 0; ky < 3; ++ky)
        for (int kx = 0; kx < 3; ++kx) ++seen[ConvWeightIndex(s, o, i, ky, kx)];
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(seen.size()));
  // The 16 channels of a block are one contiguous vector.
  EXPECT_EQ(ConvWeightIndex(s, 17, 2, 1, 0) - ConvWeightIndex(s, 16, 2, 1, 0), 1u);
}

const ConvCase kOddConvCases[] = {
    ConvCase{{3, 13, 11, 16, 7, 2, 3}, false, true},     // conv1-like
    ConvCase{{5, 9, 10, 32, 3, 1, 1}, true, true},       // residual 3x3
    ConvCase{{6, 7, 5, 48, 3, 2, 1}, false, false},      // stride 2, 3 blocks
    ConvCase{{9, 5, 7, 16, 1, 2, 0}, false, false},      // downsample
    ConvCase{{19, 3, 3, 16, 1, 1, 0}, true, false},      // pointwise, 1 row
    ConvCase{{1, 1, 1, 16, 3, 1, 1}, false, true},       // 1x1 image
    ConvCase{{4, 9, 7, 32, 3, 2, 1, 2}, true, true},     // batch of 2
    ConvCase{{3, 11, 13, 16, 7, 2, 3, 3}, false, true},  // batch of 3
    ConvCase{{3, 20, 37, 64, 7, 2, 3, 2}, false, true},  // stride 2, rows of 19
    ConvCase{{64, 3, 3, 80, 3, 1, 1, 2}, true, true},    // 18 pixels, 5 blocks
    ConvCase{{9, 5, 40, 16, 1, 2, 0}, true, false},      // 1x1 / 2, rows of 20
    ConvCase{{13, 6, 7, 32, 3, 1, 1, 2}, true, true},    // rows of 39: 32 + 7
    // Deep channel groups: 300 and 512 input channels (layer3/4-sized weight panels).
    ConvCase{{300, 5, 6, 32, 3, 1, 1, 2}, true, true},
    ConvCase{{512, 3, 3, 48, 3, 1, 1}, true, true},  // layer4-like
    // 5x5 windows: read row by row (like the stem), not tap by tap.
    ConvCase{{12, 10, 9, 16, 5, 2, 2, 2}, true, true},
    ConvCase{{20, 9, 7, 32, 5, 1, 2}, false, true}};
INSTANTIATE_TEST_SUITE_P(OddShapes, ConvTest,
                         ::testing::Combine(AllCpuLevels(), ::testing::ValuesIn(kOddConvCases)),
                         LevelAndConvName);

std::vector<uint16_t> Halves(const std::vector<float>& v) {
  std::vector<uint16_t> h(v.size());
  ref::RoundToHalf(v.size(), v.data(), h.data());
  return h;
}

// A conv case's seeded input, weights, bias and residual, and its epilogue.
struct ConvData {
  explicit ConvData(const ConvCase& c) {
    const ConvShape& s = c.shape;
    in = Random(size_t(s.in_channels) * s.in_pixels(), 1);
    w = Random(size_t(s.out_channels) * s.patch(), 2);
    bias = Random(s.out_channels, 3);
    res = Random(size_t(s.out_channels) * s.out_columns(), 4);
    e.bias = bias.data();
    e.residual = c.residual ? res.data() : nullptr;
    e.relu = c.relu;
  }
  std::vector<float> in, w, bias, res;
  ConvEpilogue e;
};

// Fails unless each output of `got` is within bound * sum |w x| (+ 1e-6 |f32
// output|) of ref::Conv2d on the f32 data; the rms error over the rms sum |w x|.
double RmsErrorWithin(const ConvShape& s, const ConvData& d, const std::vector<float>& got,
                      double bound) {
  std::vector<float> f32(got.size()), magnitude(got.size());
  ref::Conv2d(s, d.in.data(), d.w.data(), d.e, f32.data());
  std::vector<float> abs_in(d.in), abs_w(d.w);
  for (auto& v : abs_in) v = std::fabs(v);
  for (auto& v : abs_w) v = std::fabs(v);
  ref::Conv2d(s, abs_in.data(), abs_w.data(), ConvEpilogue{}, magnitude.data());
  double err2 = 0, mag2 = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    const double err = std::fabs(double(got[i]) - f32[i]);
    const double allowed = bound * magnitude[i] + 1e-6 * std::fabs(f32[i]);
    if (err > allowed) {
      ADD_FAILURE() << "element " << i << ": error " << err << " > " << allowed;
      return INFINITY;
    }
    err2 += err * err;
    mag2 += double(magnitude[i]) * magnitude[i];
  }
  return std::sqrt(err2 / mag2);
}

// `conv` (a table's f16 or bf16 conv) on `packed` weights, whole and in four
// pixel x block pieces, must give `want` bitwise.
void ExpectHalfConvBitwise(ConvF16RangeFn conv, const ConvShape& s, const std::vector<uint16_t>& in,
                           const std::vector<uint16_t>& packed, const ConvEpilogue& e,
                           const std::vector<float>& want) {
  ASSERT_NE(conv, nullptr);
  ExpectRangesBitwise(s, want, [&](int p0, int p1, int b0, int b1, float* out) {
    conv(s, in.data(), packed.data(), e, p0, p1, b0, b1, out);
  });
}

class ConvF16Test : public ::testing::TestWithParam<ConvCase> {
 protected:
  void SetUp() override {
    in_h = Halves(d.in);
    w_h = Halves(d.w);
    want.assign(d.res.size(), NAN);
    ref::Conv2dF16(GetParam().shape, in_h.data(), w_h.data(), d.e, want.data());
  }
  ConvData d{GetParam()};
  std::vector<float> want;
  std::vector<uint16_t> in_h, w_h;
};

// Half inputs and weights (relative error <= u = 2^-11 each) and chunks of
// kF16ConvChunk fused steps (each <= u of its partial sum): the error is at
// most (kF16ConvChunk + 2) u * sum |w x| (to first order). The rms error must
// also stay near the random-walk size, far below that worst case.
TEST_P(ConvF16Test, ReferenceIsWithinHalfPrecisionOfF32) {
  const double u = std::ldexp(1.0, -11);
  EXPECT_LT(RmsErrorWithin(GetParam().shape, d, want, (kF16ConvChunk + 2) * u), 2 * u);
}

// The NEON kernel's fused half FMAs are the reference's FmaHalf steps in the
// same order, so it must match bitwise, for any pixel x channel-block split.
TEST_P(ConvF16Test, NeonMatchesReferenceBitwise) {
  if (!CpuRuns(CpuLevel::kFp16))
    GTEST_SKIP() << "no FP16 arithmetic (this CPU's best level: "
                 << CpuLevelName(DetectedCpuLevel()) << ")";
  const ConvShape& s = GetParam().shape;
  std::vector<uint16_t> packed(w_h.size());
  PackConvBlocked(s, w_h.data(), packed.data());
  ExpectHalfConvBitwise(KernelsFor(CpuLevel::kFp16).conv_f16, s, in_h, packed, d.e, want);
}

INSTANTIATE_TEST_SUITE_P(OddShapes, ConvF16Test, ::testing::ValuesIn(kOddConvCases));

// A vectorized float -> 16-bit rounding `fast` gives `ref`'s bits on `v` plus
// the floats with the bit patterns `extra`.
void ExpectRoundingBitwise(void (*ref)(size_t, const float*, uint16_t*),
                           void (*fast)(size_t, const float*, uint16_t*), std::vector<float> v,
                           std::initializer_list<uint32_t> extra) {
  for (uint32_t bits : extra) {
    float f;
    std::memcpy(&f, &bits, 4);
    v.push_back(f);
  }
  std::vector<uint16_t> want(v.size()), got(v.size());
  ref(v.size(), v.data(), want.data());
  fast(v.size(), v.data(), got.data());
  EXPECT_EQ(got, want);
}

std::vector<uint16_t> Bf16s(const std::vector<float>& v) {
  std::vector<uint16_t> b(v.size());
  ref::RoundToBf16(v.size(), v.data(), b.data());
  return b;
}

class ConvBf16Test : public ::testing::TestWithParam<ConvCase> {
 protected:
  void SetUp() override {
    in_b = Bf16s(d.in);
    w_b = Bf16s(d.w);
  }
  std::vector<float> Emulated(Bf16Dot dot) const {
    std::vector<float> out(d.res.size(), NAN);
    ref::Conv2dBf16(GetParam().shape, in_b.data(), w_b.data(), d.e, out.data(), dot);
    return out;
  }
  // The table's conv_bf16 on its layout's weights must give `want` bitwise.
  void ExpectNativeBitwise(const KernelTable& kernels, const std::vector<float>& want) const {
    const ConvShape& s = GetParam().shape;
    ExpectHalfConvBitwise(kernels.conv_bf16, s, in_b, PackedBf16(kernels, s, w_b), d.e, want);
  }
  ConvData d{GetParam()};
  std::vector<uint16_t> in_b, w_b;
};

// bf16 inputs and weights (relative error <= u = 2^-8 each: products within
// (2u + u^2) of |w x|), exact products and n f32 steps (each <= 2^-24 of its
// partial sum under nearest-even, 2^-23 under round-to-odd): the error is at
// most (2u + u^2 + n step) * sum |w x|, n the steps per output. The rms error
// must stay well below that worst case, in both arithmetics.
TEST_P(ConvBf16Test, EmulationIsWithinBf16PrecisionOfF32) {
  const ConvShape& s = GetParam().shape;
  const double u = std::ldexp(1.0, -8), steps = s.kernel * s.in_channels + s.kernel + 2;
  for (auto [dot, step] : {std::pair{Bf16Dot::kVdpbf16ps, std::ldexp(1.0, -24)},
                           {Bf16Dot::kBfdot, std::ldexp(1.0, -23)}}) {
    const double bound = 2 * u + u * u + steps * step;
    EXPECT_LT(RmsErrorWithin(s, d, Emulated(dot), bound), u / 2);
  }
}

// VDPBF16PS's lane steps are DotBf16Pair's, in the same order, so the
// native kernel must match the emulation bitwise, for any pixel x block split.
TEST_P(ConvBf16Test, NativeMatchesEmulationBitwise) {
  HYDRA_KERNELS_OR_SKIP(CpuLevel::kAvx512Bf16);
  ExpectNativeBitwise(kernels, Emulated(Bf16Dot::kVdpbf16ps));
}

// BFMMLA's two pair steps per output and BFDOT's lane steps are BfdotPair's,
// in the reference's order: the same for the aarch64 kernel.
TEST_P(ConvBf16Test, BfdotMatchesItsEmulationBitwise) {
  HYDRA_KERNELS_OR_SKIP(CpuLevel::kArmv86);
  ExpectNativeBitwise(kernels, Emulated(Bf16Dot::kBfdot));
}

INSTANTIATE_TEST_SUITE_P(OddShapes, ConvBf16Test, ::testing::ValuesIn(kOddConvCases));

// Values where the instruction's order, rounding and denormal handling show
// (each also probed on the AVX512_BF16 hardware of this suite's Zen 5).
TEST(Bf16, DotStepFollowsTheInstruction) {
  auto bf = [](float x) { return FloatToBf16(x); };
  const uint16_t one = bf(1.f), half_ulp = bf(std::ldexp(1.f, -24));
  // Two half-ulps added one at a time, each a tie to even: 1, not 1 + 2^-23.
  const uint16_t a[] = {half_ulp, half_ulp}, b[] = {one, one};
  EXPECT_EQ(DotBf16Pair(1.f, a, b), 1.f);
  // The odd element first: (1 - 1) + 2^-30, not (1 + 2^-30) - 1.
  const uint16_t c[] = {bf(std::ldexp(1.f, -30)), bf(-1.f)};
  EXPECT_EQ(DotBf16Pair(1.f, c, b), std::ldexp(1.f, -30));
  // A denormal accumulator reads as zero; a denormal result is flushed.
  const uint16_t d[] = {bf(std::ldexp(1.f, -63)), 0}, e[] = {bf(std::ldexp(1.f, -63)), 0};
  EXPECT_EQ(DotBf16Pair(std::ldexp(1.f, -130), d, e), std::ldexp(1.f, -126));
  EXPECT_EQ(DotBf16Step(std::ldexp(1.f, -125), bf(-1.f), bf(std::ldexp(0.75f, -125))), 0.f);
  // Tininess after rounding: 2^-126 - 2^-151 rounds up to 2^-126 and stays;
  // 2^-126 - 2^-150 is representable at 24 bits, tiny, and flushed.
  EXPECT_EQ(DotBf16Step(std::ldexp(1.f, -126), bf(-std::ldexp(1.f, -76)), bf(std::ldexp(1.f, -75))),
            std::ldexp(1.f, -126));
  EXPECT_EQ(DotBf16Step(std::ldexp(1.f, -126), bf(-std::ldexp(1.f, -75)), bf(std::ldexp(1.f, -75))),
            0.f);
  // A denormal bf16 input reads as zero.
  EXPECT_EQ(DotBf16Step(0.f, 0x0001, bf(0x1p100f)), 0.f);
}

TEST(Bf16, NarrowsToNearestEven) {
  EXPECT_EQ(FloatToBf16(1.f), 0x3F80);
  EXPECT_EQ(FloatToBf16(1.f + std::ldexp(1.f, -8)), 0x3F80);      // tie: to even
  EXPECT_EQ(FloatToBf16(1.f + 3 * std::ldexp(1.f, -8)), 0x3F82);  // tie: to even (up)
  EXPECT_EQ(FloatToBf16(std::nextafter(1.f + std::ldexp(1.f, -8), 2.f)), 0x3F81);
  EXPECT_EQ(FloatToBf16(-0.f), 0x8000);
  EXPECT_EQ(FloatToBf16(3.4e38f), 0x7F80);  // past the largest bf16: Inf
  EXPECT_TRUE(std::isnan(Bf16ToFloat(FloatToBf16(NAN))));
  for (uint32_t h = 0; h < 0x7F80; ++h) ASSERT_EQ(FloatToBf16(Bf16ToFloat(h)), h) << h;
  // The vectorized rounding is bitwise the reference, ties, denormals and NaN included.
  ExpectRoundingBitwise(
      ref::RoundToBf16, fast::RoundToBf16, Random(1000, 11),
      {0x3F808000u, 0x3F818000u, 0x007FFFFFu, 0x80000001u, 0x7F7FFFFFu, 0x7FC00001u, 0xFF800000u});
}

// Row pairs and row quads of rows of 21 values (7 taps x 3 channels).
TEST(Bf16, RowGroupPackingHoldsEveryRowValueOnce) {
  const ConvShape s{3, 5, 5, 32, 7, 2, 3};
  std::vector<uint16_t> w(size_t(s.out_channels) * s.patch());
  for (size_t i = 0; i < w.size(); ++i) w[i] = static_cast<uint16_t>(i + 1);  // distinct, not 0
  std::vector<uint16_t> canonical(w);
  std::sort(canonical.begin(), canonical.end());
  struct Layout {
    int g;
    size_t (*values)(const ConvShape&);
    void (*pack)(const ConvShape&, const uint16_t*, uint16_t*);
  };
  for (const Layout& l : {Layout{2, PackedConvRowPairValues, PackConvRowPairs},
                          Layout{4, PackedConvRowQuadValues, PackConvRowQuads}}) {
    SCOPED_TRACE("groups of " + std::to_string(l.g));
    const int groups = (21 + l.g - 1) / l.g, zeros = groups * l.g - 21;  // per block row, channel
    std::vector<uint16_t> packed(l.values(s), 0xFFFF);
    l.pack(s, w.data(), packed.data());
    ASSERT_EQ(packed.size(), size_t(2) * 7 * groups * kConvBlock * l.g);
    // Value v of block b's row ky for the block's channel o.
    auto at = [&](int b, int ky, int v, int o) {
      return ((size_t(b) * 7 + ky) * groups + v / l.g) * kConvBlock * l.g + o * l.g + v % l.g;
    };
    // Block 1, row ky 2, values 8 and 9 (tap 2 channel 2, tap 3 channel 0), channel 17.
    EXPECT_EQ(packed[at(1, 2, 8, 1)], w[OihwIndex(s, 17, 2, 2, 2)]);
    EXPECT_EQ(packed[at(1, 2, 9, 1)], w[OihwIndex(s, 17, 0, 2, 3)]);
    EXPECT_EQ(packed[at(0, 6, 21, 5)], 0);  // past the row
    // Every weight once; the zeros past each row are the only others.
    std::vector<uint16_t> sorted(packed);
    std::sort(sorted.begin(), sorted.end());
    const long padding = long(zeros) * 2 * 7 * kConvBlock;
    EXPECT_EQ(std::count(sorted.begin(), sorted.end(), 0), padding);
    EXPECT_TRUE(
        std::equal(sorted.begin() + padding, sorted.end(), canonical.begin(), canonical.end()));
  }
}

TEST(Int8, OctetPackingHoldsEveryRowByteOnce) {
  // Cin 3 -> 4 with a zero channel; rows of 7 x 4 = 28 bytes: 4 octets, the last half zero.
  const ConvShape s{3, 9, 9, 32, 7, 2, 3};
  std::vector<int8_t> w(size_t(s.out_channels) * s.patch());
  for (size_t i = 0; i < w.size(); ++i)
    w[i] = static_cast<int8_t>((i % 2 ? -1 : 1) * static_cast<int>(i % 127 + 1));
  std::vector<int8_t> packed(PackedConvInt8OctetBytes(s), -1);
  PackConvInt8Octets(s, w.data(), packed.data());
  ASSERT_EQ(packed.size(), size_t(2) * 7 * 4 * 128);
  // Block 1, row ky 5, octet 2 (bytes 16..23: taps 4 and 5), channel 19, byte 6 (tap 5, channel 2).
  EXPECT_EQ(packed[((size_t(1) * 7 + 5) * 4 + 2) * 128 + 3 * 8 + 6], w[OihwIndex(s, 19, 2, 5, 5)]);
  EXPECT_EQ(packed[((size_t(1) * 7 + 5) * 4 + 2) * 128 + 3 * 8 + 7], 0);  // padding channel
  EXPECT_EQ(packed[((size_t(0) * 7 + 6) * 4 + 3) * 128 + 9 * 8 + 5], 0);  // past the row
  // Every weight once: the padding channel (7 taps) and the last half octet (4 bytes)
  // of each channel row are the only zeros (the weights are never 0).
  EXPECT_EQ(std::count(packed.begin(), packed.end(), 0), 32 * 7 * (7 + 4));
}

class LevelTest : public ::testing::TestWithParam<CpuLevel> {};

TEST_P(LevelTest, LinearMatchesReference) {
  HYDRA_KERNELS_OR_SKIP(GetParam());
  for (int n : {1, 3, 4, 5, 13}) {
    for (int k : {1, 15, 16, 37, 100}) {
      const auto w = Random(size_t(n) * k, 7), x = Random(k, 8), b = Random(n, 9);
      std::vector<float> want(n), got(n);
      ref::Linear(n, k, w.data(), b.data(), x.data(), want.data());
      kernels.linear_f32(0, n, k, w.data(), b.data(), x.data(), got.data());
      ExpectClose(got, want, 1e-5f);
      kernels.linear_f32(0, n, k, w.data(), nullptr, x.data(), got.data());
      ref::Linear(n, k, w.data(), nullptr, x.data(), want.data());
      ExpectClose(got, want, 1e-5f);
    }
  }
}

TEST(SpatialSoftmax, PeakedMapGivesItsCoordinates) {
  // One channel, identity keypoint weight: a single hot pixel at (y=1, x=3)
  // of a 3x5 map lands on linspace coordinates x = 0.5, y = 0.
  std::vector<float> in(15, 0.f);
  in[1 * 5 + 3] = 100.f;
  const float w = 1.f, b = 0.f;
  float out[2];
  ref::SpatialSoftmax(1, 3, 5, 1, 1.f, in.data(), &w, &b, out);
  EXPECT_NEAR(out[0], 0.5f, 1e-6f);
  EXPECT_NEAR(out[1], 0.0f, 1e-6f);
}

TEST(MaxPool, PadsWithMinusInfinity) {
  const std::vector<float> in = {-5, -4, -3, -2, -1, -6, -7, -8, -9};  // 1x3x3x1
  std::vector<float> out(4);
  ref::MaxPool2d(1, 3, 3, 1, 3, 2, 1, in.data(), out.data());
  EXPECT_EQ(out, (std::vector<float>{-1, -1, -1, -1}));
}

// Bitwise the reference, in two row ranges, with vector and tail channels;
// NaN inputs are skipped and the first of equal zeros kept, as there.
TEST_P(LevelTest, MaxPoolMatchesReferenceBitwise) {
  HYDRA_KERNELS_OR_SKIP(GetParam());
  for (auto [h, w] : {std::pair{1, 1}, {2, 3}, {5, 4}, {7, 9}, {42, 42}, {13, 40}}) {
    for (int channels : {3, 19, 64}) {
      const int images = 2, oh = (h - 1) / 2 + 1, ow = (w - 1) / 2 + 1;
      auto in = Random(size_t(images) * h * w * channels, 21);
      for (size_t i = 0; i < in.size(); i += 7) in[i] = i % 3 == 0 ? NAN : i % 3 == 1 ? -0.f : 0.f;
      std::vector<float> want(size_t(images) * oh * ow * channels), got(want.size(), 1.f);
      ref::MaxPool2d(images, h, w, channels, 3, 2, 1, in.data(), want.data());
      kernels.maxpool3x3s2(h, w, channels, 0, 1, in.data(), got.data());
      kernels.maxpool3x3s2(h, w, channels, 1, images * oh, in.data(), got.data());
      EXPECT_EQ(0, std::memcmp(got.data(), want.data(), sizeof(float) * got.size()))
          << h << "x" << w << "x" << channels;
    }
  }
}

TEST_P(LevelTest, SpatialSoftmaxMatchesReference) {
  HYDRA_KERNELS_OR_SKIP(GetParam());
  for (auto [h, w] : {std::pair{1, 1}, {3, 3}, {3, 5}, {7, 9}}) {
    for (int channels : {19, 64}) {
      const int keypoints = 5;
      const auto in = Random(size_t(h) * w * channels, 22), wt = Random(keypoints * channels, 23),
                 b = Random(keypoints, 24);
      std::vector<float> want(2 * keypoints), got(2 * keypoints, NAN), logits(keypoints * h * w);
      ref::SpatialSoftmax(channels, h, w, keypoints, 0.7f, in.data(), wt.data(), b.data(),
                          want.data());
      fast::SpatialSoftmax(kernels, channels, h, w, keypoints, 0.7f, in.data(), wt.data(), b.data(),
                           logits.data(), got.data());
      ExpectClose(got, want, 1e-5f);
    }
  }
}

TEST(LstmCell, MatchesClosedForm) {
  const float gates[4] = {0.3f, -0.2f, 0.5f, 1.0f};  // i f g o, hidden 1
  float h = 0.f, c = 0.7f;
  ref::LstmCell(1, gates, &h, &c);
  auto sig = [](float x) { return 1.f / (1.f + std::exp(-x)); };
  const float cn = sig(-0.2f) * 0.7f + sig(0.3f) * std::tanh(0.5f);
  EXPECT_NEAR(c, cn, 1e-7f);
  EXPECT_NEAR(h, sig(1.f) * std::tanh(cn), 1e-7f);
}

// int8: the fast conv and GEMV hold the same integers as the reference ones.
class ConvInt8Test : public ::testing::TestWithParam<LevelAndConv> {};

TEST_P(ConvInt8Test, FastMatchesReference) {
  HYDRA_KERNELS_OR_SKIP(std::get<0>(GetParam()));
  const ConvCase c = std::get<1>(GetParam());
  const ConvShape& s = c.shape;
  const size_t in_n = size_t(s.in_channels) * s.in_pixels();
  const size_t out_n = size_t(s.out_channels) * s.out_columns();
  auto in = Random(in_n, 11);
  for (auto& v : in) v = v < 0.f ? 0.f : v;  // int8 conv inputs follow a ReLU
  std::vector<int8_t> w(size_t(s.out_channels) * s.patch());
  std::mt19937 rng(12);
  for (auto& v : w) v = static_cast<int8_t>(int(rng() % 255) - 127);
  const auto scale = Random(s.out_channels, 13), bias = Random(s.out_channels, 14);
  std::vector<float> w_scale(scale.size());
  for (size_t i = 0; i < scale.size(); ++i) w_scale[i] = 0.01f + 0.001f * std::fabs(scale[i]);
  const auto res = Random(out_n, 15);
  ConvEpilogue e;
  e.bias = bias.data();
  e.residual = c.residual ? res.data() : nullptr;
  e.relu = c.relu;
  std::vector<float> want(out_n), got(out_n, NAN);
  std::vector<uint8_t> scratch(fast::ConvInt8ScratchBytes(s), 0xAB);
  ref::Conv2dInt8(s, in.data(), w.data(), w_scale.data(), e, want.data());
  std::vector<int8_t> packed(PackedConvInt8Bytes(s));
  PackConvInt8(s, w.data(), packed.data());
  fast::Conv2dInt8(kernels, s, in.data(), packed.data(), w_scale.data(), e, scratch.data(),
                   got.data());
  ExpectClose(got, want, 1e-5f);
}

INSTANTIATE_TEST_SUITE_P(
    OddShapes, ConvInt8Test,
    ::testing::Combine(
        AllCpuLevels(),
        ::testing::Values(ConvCase{{4, 9, 7, 10, 3, 1, 1}, true, true},
                          ConvCase{{8, 11, 13, 37, 3, 2, 1, 2}, false, true},  // batch, stride 2
                          ConvCase{{12, 5, 6, 7, 1, 2, 0}, false, false},      // downsample
                          ConvCase{{64, 3, 3, 13, 3, 1, 1, 2}, true, false},   // 1 panel of 18
                          ConvCase{{36, 7, 9, 9, 3, 1, 1, 2}, true, true},     // quantize tails
                          ConvCase{{132, 4, 6, 6, 3, 1, 1}, true, true},      // depth 1188, 24 cols
                          ConvCase{{16, 2, 2, 9, 3, 1, 1}, true, true},       // 4 cols, depth 144
                          ConvCase{{3, 21, 19, 8, 7, 2, 3, 2}, false, true},  // conv1: Cin 3 -> 4
                          ConvCase{{8, 3, 7, 11, 3, 1, 1}, true, true})),     // 21 cols: 16 + 5
    LevelAndConvName);

// A direct int8 conv holds ref::Conv2dInt8's integers and epilogue, so its
// outputs are bitwise the reference's, for any pixel x block split, with and
// without a bias; weights drawn from [-wmax, wmax].
void ExpectDirectInt8MatchesReference(const KernelTable& kernels, ConvInt8RangeFn conv,
                                      const ConvCase& c, int wmax) {
  ASSERT_NE(conv, nullptr);
  const ConvShape& s = c.shape;
  ConvData d{c};
  for (auto& v : d.in) v = v < 0.f ? 0.f : v;  // int8 conv inputs follow a ReLU
  std::vector<int8_t> w(size_t(s.out_channels) * s.patch());
  std::mt19937 rng(12);
  for (auto& v : w) v = static_cast<int8_t>(int(rng() % (2 * wmax + 1)) - wmax);
  w[0] = static_cast<int8_t>(wmax);  // the extremes are reached
  w[1] = static_cast<int8_t>(-wmax);
  std::vector<float> w_scale(s.out_channels);
  for (size_t i = 0; i < w_scale.size(); ++i) w_scale[i] = 0.01f + 0.0003f * static_cast<float>(i);
  const bool octets = kernels.int8_direct_layout == Int8DirectLayout::kOctets;
  std::vector<int8_t> packed(octets ? PackedConvInt8OctetBytes(s) : PackedConvInt8Bytes(s));
  (octets ? PackConvInt8Octets : PackConvInt8Quads)(s, w.data(), packed.data());
  const float x_scale = U8Scale(d.in.size(), d.in.data());
  std::vector<uint8_t> in_q(size_t(s.int8_channels()) * s.in_pixels());
  fast::QuantizeToPixelMajor(kernels, s, d.in.data(), x_scale, 0, s.in_pixels(), in_q.data());
  for (const bool with_bias : {true, false}) {
    SCOPED_TRACE(with_bias ? "bias" : "no bias");
    ConvEpilogue e = d.e;
    if (!with_bias) e.bias = nullptr;
    std::vector<float> want(size_t(s.out_channels) * s.out_columns());
    ref::Conv2dInt8(s, d.in.data(), w.data(), w_scale.data(), e, want.data());
    ExpectRangesBitwise(s, want, [&](int p0, int p1, int b0, int b1, float* out) {
      conv(s, in_q.data(), packed.data(), w_scale.data(), x_scale, e, p0, p1, b0, b1, out);
    });
  }
}

// VPDPBUSD (AVX-VNNI and AVX-512 VNNI) and USMMLA (armv86), full int8 weights.
class ConvInt8DirectTest : public ::testing::TestWithParam<LevelAndConv> {};

TEST_P(ConvInt8DirectTest, MatchesReferenceBitwise) {
  HYDRA_KERNELS_OR_SKIP(std::get<0>(GetParam()));
  ExpectDirectInt8MatchesReference(kernels, kernels.conv_int8_direct, std::get<1>(GetParam()), 127);
}

INSTANTIATE_TEST_SUITE_P(OddShapes, ConvInt8DirectTest,
                         ::testing::Combine(::testing::Values(CpuLevel::kAvxVnni,
                                                              CpuLevel::kAvx512Vnni,
                                                              CpuLevel::kArmv86),
                                            ::testing::ValuesIn(kOddConvCases)),
                         LevelAndConvName);

// VPMADDUBSW on 7-bit weights: AVX2 and AVX-512 without an int8 dot product.
class ConvInt7DirectTest : public ::testing::TestWithParam<LevelAndConv> {};

TEST_P(ConvInt7DirectTest, MatchesReferenceBitwise) {
  HYDRA_KERNELS_OR_SKIP(std::get<0>(GetParam()));
  ExpectDirectInt8MatchesReference(kernels, kernels.conv_int8_direct7, std::get<1>(GetParam()),
                                   fast::kInt7Max);
}

INSTANTIATE_TEST_SUITE_P(OddShapes, ConvInt7DirectTest,
                         ::testing::Combine(::testing::Values(CpuLevel::kAvx2, CpuLevel::kAvx512),
                                            ::testing::ValuesIn(kOddConvCases)),
                         LevelAndConvName);

TEST_P(LevelTest, LinearInt8MatchesReferenceForSignedAndUnsignedInputs) {
  HYDRA_KERNELS_OR_SKIP(GetParam());
  for (bool unsigned_input : {false, true}) {
    for (int n : {1, 4, 7, 13}) {
      for (int k : {1, 63, 64, 65, 200}) {
        std::vector<int8_t> w(size_t(n) * k);
        std::mt19937 rng(n * 1000 + k);
        for (auto& v : w) v = static_cast<int8_t>(int(rng() % 255) - 127);
        std::vector<float> w_scale(n, 0.02f);
        auto x = Random(k, 16);
        if (unsigned_input)
          for (auto& v : x) v = std::fabs(v);
        const auto b = Random(n, 17);
        std::vector<int32_t> sums(n);
        Int8RowSums(n, k, w.data(), sums.data());
        std::vector<float> want(n), got(n);
        ref::LinearInt8(n, k, w.data(), w_scale.data(), b.data(), x.data(), unsigned_input,
                        want.data());
        std::vector<uint8_t> xq(k);
        float x_scale;
        if (unsigned_input) {
          x_scale = U8Scale(k, x.data());
          QuantizeU8(k, x.data(), x_scale, xq.data());
        } else {
          x_scale = S8Scale(k, x.data());
          QuantizeS8Biased(k, x.data(), x_scale, xq.data());
        }
        kernels.linear_int8(0, n, k, w.data(), w_scale.data(), sums.data(), xq.data(),
                            unsigned_input ? 0 : 128, x_scale, b.data(), got.data());
        ExpectClose(got, want, 1e-5f);
      }
    }
  }
}

TEST(Half, WidensEveryClassOfHalfExactly) {
  EXPECT_EQ(HalfToFloat(0x3C00), 1.f);
  EXPECT_EQ(HalfToFloat(0xC000), -2.f);
  EXPECT_EQ(HalfToFloat(0x7BFF), 65504.f);
  EXPECT_EQ(HalfToFloat(0x0001), std::ldexp(1.f, -24));  // smallest subnormal
  EXPECT_EQ(HalfToFloat(0x03FF), std::ldexp(1023.f, -24));
  EXPECT_TRUE(std::signbit(HalfToFloat(0x8000)) && HalfToFloat(0x8000) == 0.f);
  EXPECT_TRUE(std::isinf(HalfToFloat(0x7C00)));
  EXPECT_TRUE(std::isnan(HalfToFloat(0x7E00)));
}

TEST(Half, NarrowsToNearestEven) {
  EXPECT_EQ(FloatToHalf(1.f), 0x3C00);
  EXPECT_EQ(FloatToHalf(1.f + std::ldexp(1.f, -11)), 0x3C00);      // tie: to even
  EXPECT_EQ(FloatToHalf(1.f + 3 * std::ldexp(1.f, -11)), 0x3C02);  // tie: to even (up)
  EXPECT_EQ(FloatToHalf(std::nextafter(1.f + std::ldexp(1.f, -11), 2.f)), 0x3C01);
  EXPECT_EQ(FloatToHalf(-65519.f), 0xFBFF);
  EXPECT_EQ(FloatToHalf(65520.f), 0x7C00);                  // overflows to Inf
  EXPECT_EQ(FloatToHalf(std::ldexp(1.f, -25)), 0x0000);     // half the smallest subnormal: to 0
  EXPECT_EQ(FloatToHalf(std::ldexp(3.f, -25)), 0x0002);     // 1.5 subnormal steps: to even
  EXPECT_EQ(FloatToHalf(std::ldexp(2047.f, -25)), 0x0400);  // carries into the smallest normal
  EXPECT_EQ(FloatToHalf(-0.f), 0x8000);
  // A double just below a half midpoint (1 + 2^-11 - 2^-40) would round to the
  // midpoint as a float, then to even: up. Rounded once, it goes down.
  EXPECT_EQ(DoubleToHalf(1.0 + std::ldexp(1.0, -10) + std::ldexp(1.0, -11) - std::ldexp(1.0, -40)),
            0x3C01);
  for (uint32_t h = 0; h < 0x7C00; ++h) ASSERT_EQ(FloatToHalf(HalfToFloat(h)), h) << h;
  // The vectorized rounding is bitwise the reference: ties, subnormals,
  // overflow and NaNs of any payload included.
  ExpectRoundingBitwise(
      ref::RoundToHalf, fast::RoundToHalf, Random(1001, 12),
      {0x3F801000u, 0x3F803000u, 0x33000000u, 0x33C00000u, 0x477FF000u, 0xC77FF000u, 0x477FEFFFu,
       0x80000001u, 0x7FC00001u, 0xFFE00000u, 0x7F800001u, 0xFF800000u, 0x38800000u, 0x387FE000u});
}

TEST(Half, FusedMultiplyAddRoundsOnce) {
  // (1 + 2^-10)(1 - 2^-11) - 1 = 2^-11 - 2^-21: rounding the product first
  // (to 1) would give 0.
  const uint16_t a = FloatToHalf(1.f + std::ldexp(1.f, -10));
  const uint16_t b = FloatToHalf(1.f - std::ldexp(1.f, -11));
  EXPECT_EQ(HalfToFloat(FmaHalf(a, b, FloatToHalf(-1.f))),
            std::ldexp(1.f, -11) - std::ldexp(1.f, -21));
  EXPECT_EQ(FmaHalf(FloatToHalf(2.f), FloatToHalf(3.f), FloatToHalf(1.f)), FloatToHalf(7.f));
  EXPECT_EQ(FmaHalf(FloatToHalf(256.f), FloatToHalf(256.f), 0), 0x7C00);  // 65536: Inf
}

TEST_P(LevelTest, LinearF16MatchesReference) {
  HYDRA_KERNELS_OR_SKIP(GetParam());
  for (int n : {1, 4, 5, 13}) {
    for (int k : {1, 15, 16, 17, 100}) {
      std::vector<uint16_t> w(size_t(n) * k);
      std::mt19937 rng(n * 31 + k);
      for (auto& v : w) v = static_cast<uint16_t>(0x3000 + rng() % 0x0C00) | (rng() & 1) << 15;
      const auto x = Random(k, 18), b = Random(n, 19);
      std::vector<float> want(n), got(n);
      ref::LinearF16(n, k, w.data(), b.data(), x.data(), want.data());
      kernels.linear_f16(0, n, k, w.data(), b.data(), x.data(), got.data());
      ExpectClose(got, want, 1e-5f);
    }
  }
}

// Pixel-major uint8 with zero padding to c4 channels, as QuantizeU8 rounds:
// half steps, negatives, values past 255 and shallow, odd and deep inputs.
TEST_P(LevelTest, QuantizePixelsMatchesQuantizeU8) {
  const KernelTable& kernels = KernelsFor(GetParam());
  for (const int channels : {1, 3, 4, 5, 16, 17, 20, 64}) {
    const int c4 = (channels + 3) / 4 * 4, pixels = 13;
    std::vector<float> x = Random(static_cast<size_t>(pixels) * channels, channels);
    for (size_t i = 0; i < x.size(); ++i) x[i] = x[i] * 300.f + static_cast<float>(i % 4) * 0.5f;
    const float inv = 1.f / 0.75f;
    std::vector<uint8_t> want(static_cast<size_t>(pixels) * c4, 0), got(want.size(), 0xAB);
    for (int p = 0; p < pixels; ++p)
      QuantizeU8(channels, x.data() + p * channels, 0.75f, want.data() + p * c4);
    kernels.quantize_pixels(channels, c4, x.data(), inv, 0, pixels, got.data());
    EXPECT_EQ(got, want) << channels << " channels";
  }
}

TEST(Quantize, RoundsHalfAwayFromZeroAndClamps) {
  const float x[] = {0.f, 0.49f, 0.5f, 1.5f, -0.5f, -1.5f, 300.f, -300.f};
  int8_t s[8];
  QuantizeS8(8, x, 1.f, s);
  EXPECT_EQ(std::vector<int>(s, s + 8), (std::vector<int>{0, 0, 1, 2, -1, -2, 127, -127}));
  uint8_t u[8];
  QuantizeU8(8, x, 1.f, u);
  EXPECT_EQ(std::vector<int>(u, u + 8), (std::vector<int>{0, 0, 1, 2, 0, 0, 255, 0}));
  EXPECT_FLOAT_EQ(U8Scale(8, x), 300.f / 255.f);
  EXPECT_FLOAT_EQ(S8Scale(8, x), 300.f / 127.f);
}

TEST(Quantize, MaxOfFindsTheMaximumAnywhere) {
  for (size_t n : {1, 15, 16, 17, 40, 64, 65, 100}) {
    for (size_t at = 0; at < n; at += 7) {
      std::vector<float> x(n, -2.f);
      x[n / 2] = 0.25f;
      x[at] = 3.f + at;
      EXPECT_EQ(MaxOf(n, x.data()), 3.f + at) << n << " " << at;
    }
    EXPECT_EQ(MaxOf(n, std::vector<float>(n, -1.f).data()), 0.f);
  }
}

INSTANTIATE_TEST_SUITE_P(AllLevels, LevelTest, AllCpuLevels(), CpuLevelParamName);

}  // namespace
}  // namespace hydra
