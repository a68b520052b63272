// The Winograd F(2x2, 3x3) conv held to ref::Conv2d, and its splits to
// itself (bitwise).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "cpu_levels.h"
#include "kernels/conv2d.h"
#include "random_floats.h"

namespace hydra {
namespace {

struct WinogradCase {
  ConvShape shape;
  bool residual, relu;
};

using LevelAndCase = std::tuple<CpuLevel, WinogradCase>;
class WinogradTest : public ::testing::TestWithParam<LevelAndCase> {};

std::vector<float> Abs(std::vector<float> v) {
  for (float& x : v) x = std::fabs(x);
  return v;
}

std::vector<float> Winograd(const KernelTable& k, const ConvShape& s, const std::vector<float>& in,
                            const std::vector<float>& u, const ConvEpilogue& e, int tile0,
                            int tile1, int block0, int block1, std::vector<float>* out) {
  std::vector<float> scratch(fast::WinogradScratchFloats(s), NAN);
  fast::Conv2dWinogradRange(k, s, in.data(), u.data(), e, tile0, tile1, block0, block1,
                            scratch.data(), out->data());
  return *out;
}

TEST_P(WinogradTest, MatchesTheReferenceWithinRounding) {
  HYDRA_KERNELS_OR_SKIP(std::get<0>(GetParam()));
  const WinogradCase c = std::get<1>(GetParam());
  const ConvShape& s = c.shape;
  const size_t out_n = size_t(s.out_channels) * s.out_columns();
  const auto in = Random(size_t(s.in_channels) * s.in_pixels(), 11);
  const auto w = Random(size_t(s.out_channels) * s.patch(), 12);
  const auto bias = Random(s.out_channels, 13);
  const auto res = Random(out_n, 14);
  ConvEpilogue e;
  e.bias = bias.data();
  e.residual = c.residual ? res.data() : nullptr;
  e.relu = c.relu;
  std::vector<float> u(fast::WinogradWeightFloats(s));
  fast::WinogradWeights(s, w.data(), u.data());

  std::vector<float> want(out_n), scale(out_n), got(out_n, NAN);
  ref::Conv2d(s, in.data(), w.data(), e, want.data());
  // Per output, sum |w x| + |bias| (+ |residual|): the scale of its rounding error.
  const auto abs_bias = Abs(bias), abs_res = Abs(res);
  ConvEpilogue abs_e;
  abs_e.bias = abs_bias.data();
  abs_e.residual = c.residual ? abs_res.data() : nullptr;
  ref::Conv2d(s, Abs(in).data(), Abs(w).data(), abs_e, scale.data());
  const int tiles = fast::WinogradTiles(s), blocks = s.out_channels / kConvBlock;
  Winograd(kernels, s, in, u, e, 0, tiles, 0, blocks, &got);
  for (size_t i = 0; i < out_n; ++i)
    ASSERT_NEAR(got[i], want[i], 1e-5f * scale[i]) << "output " << i << " of " << out_n;

  // Any split into tile ranges x channel-block ranges is bitwise the whole.
  std::vector<float> pieces(out_n, NAN);
  for (auto [t0, t1] : {std::pair{0, tiles / 3}, {tiles / 3, tiles}})
    for (auto [b0, b1] : {std::pair{0, blocks / 2}, {blocks / 2, blocks}})
      Winograd(kernels, s, in, u, e, t0, t1, b0, b1, &pieces);
  EXPECT_EQ(pieces, got);
}

const WinogradCase kWinogradCases[] = {
    WinogradCase{{16, 9, 10, 16, 3, 1, 1}, false, true},    // odd rows: half tiles at the bottom
    WinogradCase{{32, 7, 5, 48, 3, 1, 1, 2}, true, true},   // batch 2, odd columns, 3 blocks
    WinogradCase{{16, 21, 30, 32, 3, 1, 1}, true, false},   // 165 tiles: three chunks
    WinogradCase{{64, 1, 1, 16, 3, 1, 1}, false, false},    // one pixel, all padding around it
    WinogradCase{{256, 6, 7, 32, 3, 1, 1, 2}, true, true},  // deep: sliced channel depth
    WinogradCase{{512, 3, 3, 32, 3, 1, 1}, false, true}};   // the deepest ResNet-18 input
std::string LevelAndCaseName(const ::testing::TestParamInfo<LevelAndCase>& p) {
  return std::string(CpuLevelName(std::get<0>(p.param))) + "_" + std::to_string(p.index);
}

INSTANTIATE_TEST_SUITE_P(OddShapes, WinogradTest,
                         ::testing::Combine(AllCpuLevels(), ::testing::ValuesIn(kWinogradCases)),
                         LevelAndCaseName);

TEST(Winograd, SuitsTheStagesWhoseTilesFitAndWeightsStaySmall) {
  auto suits = [](int c, int h, int w) { return fast::WinogradSuits({c, h, w, c, 3, 1, 1}); };
  // ResNet-18 inner convs at the 216x288 crop and at 84x84.
  EXPECT_TRUE(suits(64, 54, 72));
  EXPECT_TRUE(suits(128, 27, 36));
  EXPECT_TRUE(suits(256, 14, 18));
  EXPECT_TRUE(suits(64, 21, 21));
  EXPECT_TRUE(suits(256, 6, 6));
  EXPECT_FALSE(suits(512, 14, 18));  // 16 x 512 x 512 transformed weights
  EXPECT_FALSE(suits(256, 7, 9));    // 80 outputs computed for 63 (layer4's map at 216x288)
  EXPECT_FALSE(suits(128, 3, 3));    // 16 outputs computed for 9
  EXPECT_FALSE(suits(8, 20, 20));    // too shallow
  EXPECT_FALSE(suits(24, 20, 20));   // not whole 16-channel vectors
  EXPECT_FALSE(fast::WinogradSuits({64, 54, 72, 128, 3, 2, 1}));  // stride 2
  EXPECT_FALSE(fast::WinogradSuits({64, 54, 72, 128, 1, 1, 0}));  // 1x1
}

}  // namespace
}  // namespace hydra
