// The int16 conv of a camera's pixels (kernels/conv2d_int16.h): every fast
// variant bitwise the reference on odd shapes and splits, the pixel
// quantization bitwise the portable one, and the sums exact at the depth
// bound.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "conv_ranges.h"
#include "cpu_levels.h"
#include "kernels/conv2d_int16.h"
#include "kernels/packing/weight_packing.h"
#include "kernels/quantize.h"

namespace hydra {
namespace {

constexpr float kPixelScale = 1.f / 255.f;

struct Int16Case {
  ConvShape shape;
  bool residual, relu;
};

// Frames (whole pixels times the scale), int16 weights with both extremes,
// and the epilogue's tensors.
struct Int16Data {
  explicit Int16Data(const Int16Case& c) : s(c.shape) {
    std::mt19937 rng(7);
    in.resize(size_t(s.in_channels) * s.in_pixels());
    for (auto& v : in) v = static_cast<float>(rng() % 256) * kPixelScale;
    in[0] = 255.f * kPixelScale;
    w.resize(size_t(s.out_channels) * s.patch());
    for (auto& v : w) v = static_cast<int16_t>(int(rng() % (2 * kInt16Max + 1)) - kInt16Max);
    w[0] = kInt16Max;
    w[1] = -kInt16Max;
    for (int o = 0; o < s.out_channels; ++o) w_scale.push_back(1e-5f * static_cast<float>(o + 1));
    bias.resize(s.out_channels);
    for (auto& v : bias) v = static_cast<float>(int(rng() % 200) - 100) * 0.01f;
    residual.resize(size_t(s.out_channels) * s.out_columns());
    for (auto& v : residual) v = static_cast<float>(int(rng() % 200) - 100) * 0.01f;
    e.bias = bias.data();
    e.residual = c.residual ? residual.data() : nullptr;
    e.relu = c.relu;
  }
  ConvShape s;
  std::vector<float> in, w_scale, bias, residual;
  std::vector<int16_t> w;
  ConvEpilogue e;
};

const Int16Case kCases[] = {
    {{3, 13, 11, 16, 7, 2, 3}, false, true},               // stem-like: rows of 21 (odd)
    {{3, 20, 37, 64, 7, 2, 3, 2}, false, true},            // 4 blocks, batch 2
    {{3, 11, 13, 32, 7, 2, 3, 3}, true, true},             // batch 3, residual
    {{5, 9, 10, 32, 3, 1, 1}, true, false},                // rows of 15
    {{4, 9, 7, 48, 3, 2, 1, 2}, false, true},              // even rows, 3 blocks
    {{19, 3, 3, 16, 1, 1, 0}, true, false},                // 1x1, rows of 19
    {{1, 1, 1, 16, 3, 1, 1}, false, true},                 // 1x1 image
    {{13, 6, 7, 80, 3, 1, 1, 2}, true, true},              // rows of 39, 5 blocks
    {{kInt16MaxDepth, 2, 3, 16, 1, 1, 0}, false, false}};  // the deepest sum

class ConvInt16Test : public ::testing::TestWithParam<std::tuple<CpuLevel, Int16Case>> {};

TEST_P(ConvInt16Test, FastMatchesReferenceBitwise) {
  HYDRA_KERNELS_OR_SKIP(std::get<0>(GetParam()));
  if (kernels.conv_int16 == nullptr)
    GTEST_SKIP() << "no int16 conv at this level (the reference runs)";
  const Int16Data d(std::get<1>(GetParam()));
  const ConvShape& s = d.s;
  std::vector<uint16_t> packed(PackedConvRowPairValues(s));
  PackConvRowPairs(s, reinterpret_cast<const uint16_t*>(d.w.data()), packed.data());
  const auto* wp = reinterpret_cast<const int16_t*>(packed.data());
  std::vector<int16_t> in_q(d.in.size() + kInt16InputSlack, 0);
  QuantizeU8(d.in.size(), d.in.data(), kPixelScale, in_q.data());
  for (const bool with_bias : {true, false}) {
    SCOPED_TRACE(with_bias ? "bias" : "no bias");
    ConvEpilogue e = d.e;
    if (!with_bias) e.bias = nullptr;
    std::vector<float> want(size_t(s.out_channels) * s.out_columns());
    ref::Conv2dInt16(s, in_q.data(), d.w.data(), d.w_scale.data(), kPixelScale, e, want.data());
    ExpectRangesBitwise(s, want, [&](int p0, int p1, int b0, int b1, float* out) {
      kernels.conv_int16(s, in_q.data(), wp, d.w_scale.data(), kPixelScale, e, p0, p1, b0, b1, out);
    });
  }
}

std::string LevelAndCaseName(
    const ::testing::TestParamInfo<std::tuple<CpuLevel, Int16Case>>& info) {
  return std::string(CpuLevelName(std::get<0>(info.param))) + "_" + std::to_string(info.index);
}

INSTANTIATE_TEST_SUITE_P(OddShapes, ConvInt16Test,
                         ::testing::Combine(AllCpuLevels(), ::testing::ValuesIn(kCases)),
                         LevelAndCaseName);

// At the depth bound every sum of 255 * 32767 products is exact in int32:
// the reference's output is float(the int64 sum) * scale.
TEST(ConvInt16, SumsAreExactAtTheDepthBound) {
  const ConvShape s{kInt16MaxDepth, 1, 1, 16, 1, 1, 0};
  const int64_t peak = int64_t{kInt16MaxDepth} * 255 * kInt16Max;
  ASSERT_LE(peak, std::numeric_limits<int32_t>::max());
  ASSERT_GT(peak + int64_t{255} * kInt16Max, std::numeric_limits<int32_t>::max())
      << "one more input channel would overflow";
  std::vector<int16_t> in_q(kInt16MaxDepth, 255), w(size_t(16) * kInt16MaxDepth);
  for (int o = 0; o < 16; ++o)
    for (int i = 0; i < kInt16MaxDepth; ++i)
      w[size_t(o) * kInt16MaxDepth + i] = static_cast<int16_t>(o % 2 ? -kInt16Max : kInt16Max);
  const std::vector<float> w_scale(16, 1.f);
  std::vector<float> out(16);
  ref::Conv2dInt16(s, in_q.data(), w.data(), w_scale.data(), 1.f, ConvEpilogue{}, out.data());
  for (int o = 0; o < 16; ++o)
    EXPECT_EQ(out[o], static_cast<float>(o % 2 ? -peak : peak)) << "channel " << o;
}

// The pixels come back exactly from the frame's floats, and the vector
// quantization is the portable one bitwise, on ties, clamps and NaN too.
TEST(ConvInt16, PixelQuantizationIsExactAndBitwiseThePortableOne) {
  std::vector<float> x;
  for (int p = 0; p < 256; ++p) x.push_back(static_cast<float>(p) * kPixelScale);
  std::vector<int16_t> q(x.size());
  fast::QuantizePixels16(x.size(), x.data(), kPixelScale, q.data());
  for (int p = 0; p < 256; ++p) EXPECT_EQ(q[p], p);
  const float odd[] = {-1.f,
                       -0.f,
                       0.49f,
                       0.5f,
                       1.5f,
                       254.5f,
                       255.f,
                       255.4f,
                       300.f,
                       1e30f,
                       std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity(),
                       NAN};
  for (size_t n : {size_t{13}, size_t{16}, size_t{37}}) {
    std::vector<float> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = odd[i % 13];
    std::vector<int16_t> want(n), got(n, -7);
    QuantizeU8(n, v.data(), 1.f, want.data());
    fast::QuantizePixels16(n, v.data(), 1.f, got.data());
    EXPECT_EQ(got, want) << n << " values";
    EXPECT_EQ(want[0], 0);    // negative
    EXPECT_EQ(want[3], 1);    // half up
    EXPECT_EQ(want[8], 255);  // clamped
    EXPECT_EQ(want[12], 0);   // NaN
  }
}

}  // namespace
}  // namespace hydra
