#include "hydra/mode_rule.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace hydra {
namespace {

PolicyOutput WithSparseProbability(double p) {
  PolicyOutput out;
  out.has_mode = true;
  // softmax([s, d])[0] = p  <=>  d - s = log((1 - p) / p)
  out.mode_logits = {0.f, static_cast<float>(std::log((1 - p) / p))};
  return out;
}

TEST(ModeRule, ArgmaxFollowsTheLargerLogitAndTiesAreSparse) {
  ModeRule rule;
  EXPECT_EQ(rule.Decide(WithSparseProbability(0.6)), kModeSparse);
  EXPECT_EQ(rule.Decide(WithSparseProbability(0.4)), kModeDense);
  PolicyOutput tie;
  tie.has_mode = true;
  tie.mode_logits = {1.f, 1.f};
  EXPECT_EQ(rule.Decide(tie), kModeSparse);
  tie.has_mode = false;
  EXPECT_EQ(rule.Decide(tie), kModeDense);
}

TEST(ModeRule, HysteresisDoesNotFlipBetweenTheThresholds) {
  ModeRule rule;
  ModeRuleConfig config;
  config.kind = ModeRuleConfig::Kind::kHysteresis;
  config.enter_sparse = 0.7;
  config.exit_sparse = 0.3;
  ASSERT_TRUE(ModeRule::Create(config, &rule).ok());
  const std::vector<double> p = {0.5, 0.69, 0.71, 0.5, 0.31, 0.6, 0.29, 0.5, 0.69, 0.72};
  const std::vector<int> want = {kModeDense,  kModeDense, kModeSparse, kModeSparse, kModeSparse,
                                 kModeSparse, kModeDense, kModeDense,  kModeDense,  kModeSparse};
  for (size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(rule.Decide(WithSparseProbability(p[i])), want[i]) << "step " << i;
  }
  rule.Reset();  // back to "last decision dense"
  EXPECT_EQ(rule.Decide(WithSparseProbability(0.5)), kModeDense);
}

TEST(ModeRule, CreateRejectsCrossedThresholds) {
  ModeRule rule;
  ModeRuleConfig config;
  config.kind = ModeRuleConfig::Kind::kHysteresis;
  config.enter_sparse = 0.4;
  config.exit_sparse = 0.6;
  EXPECT_EQ(ModeRule::Create(config, &rule).code(), StatusCode::kInvalidArgument);
  config.enter_sparse = 1.2;
  EXPECT_FALSE(ModeRule::Create(config, &rule).ok());
}

}  // namespace
}  // namespace hydra
