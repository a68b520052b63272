// Bitwise checks of a conv kernel's ranges, shared by the kernel tests.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include "kernels/conv_shape.h"

namespace hydra {

// The floats' bit patterns: EXPECT_EQ on them is a bitwise comparison.
inline std::vector<uint32_t> Bits(const std::vector<float>& v) {
  std::vector<uint32_t> b(v.size());
  std::memcpy(b.data(), v.data(), sizeof(float) * v.size());
  return b;
}

// run(p0, p1, block0, block1, out) over the whole output, then over two
// pixel ranges x two channel-block ranges: each must give bitwise `want`.
template <typename Run>
void ExpectRangesBitwise(const ConvShape& s, const std::vector<float>& want, Run run) {
  const int pixels = s.out_columns(), blocks = s.out_channels / kConvBlock;
  std::vector<float> got(want.size(), NAN), pieces(want.size(), NAN);
  run(0, pixels, 0, blocks, got.data());
  EXPECT_EQ(Bits(got), Bits(want)) << "whole";
  for (auto [p0, p1] : {std::pair{0, pixels / 3}, {pixels / 3, pixels}})
    for (auto [b0, b1] : {std::pair{0, blocks / 2}, {blocks / 2, blocks}})
      run(p0, p1, b0, b1, pieces.data());
  EXPECT_EQ(Bits(pieces), Bits(want)) << "split";
}

}  // namespace hydra
