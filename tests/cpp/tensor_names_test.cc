// The generated tensor-name table and its pattern filler.
#include <gtest/gtest.h>

#include "net/tensor_names.h"

namespace hydra {
namespace {

using namespace tensor_names;  // NOLINT: the generated table

TEST(TensorNames, FillsEveryFieldOfAPattern) {
  EXPECT_EQ(TensorName(kBlockConv, {{"trunk", 1}, {"stage", 3}, {"block", 0}, {"conv", "conv2"}}) +
                kWeightSuffix,
            "encoder1.trunk.layer3.0.conv2.weight");
  EXPECT_EQ(TensorName(kLstm, {{"layer", 12}}) + kBiasHhSuffix, "lstm.12.bias_hh");
  EXPECT_EQ(TensorName(kPostLstm), "post_lstm");
  EXPECT_EQ(TensorName(kMlp, {{"head", "sparse"}, {"index", 0}}), "sparse.0");
}

TEST(TensorNames, KeepsAFieldWithoutAValueAsWritten) {
  EXPECT_EQ(TensorName(kMlp, {{"head", "mode"}}), "mode.{index}");
  EXPECT_EQ(TensorName("a{b", {}), "a{b");
}

}  // namespace
}  // namespace hydra
