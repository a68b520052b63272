#include "sim/eval_summary.h"

#include <gtest/gtest.h>

namespace hydra::sim {
namespace {

TEST(WilsonInterval, MatchesTheScoreIntervalAtKnownPoints) {
  struct Case {
    int k, n;
    double low, high;
  };
  // The Wilson score interval at z = 1.96, computed independently to 4 decimals.
  for (const Case& c :
       {Case{0, 10, 0.0, 0.2775}, Case{5, 10, 0.2366, 0.7634}, Case{10, 10, 0.7225, 1.0},
        Case{45, 50, 0.7864, 0.9565}, Case{1, 1, 0.2065, 1.0}}) {
    const Interval i = WilsonInterval(c.k, c.n);
    EXPECT_NEAR(i.low, c.low, 6e-5) << c.k << "/" << c.n;
    EXPECT_NEAR(i.high, c.high, 6e-5) << c.k << "/" << c.n;
  }
}

TEST(Summarize, AveragesPerEpisodeAndPerTick) {
  EpisodeResult a, b;
  a.success = true;
  a.ticks = 100;
  a.waypoint_ticks = 40;
  a.latches = 3;
  a.reached = 2;
  a.timeouts = 1;
  a.control_seconds = 0.1;
  a.max_control_seconds = 0.004;
  a.sim_seconds = 0.05;
  b.ticks = 300;
  b.unstable = true;
  b.hold_ticks = 3;
  b.unsafe_rejections = 4;
  b.control_seconds = 0.3;
  b.max_control_seconds = 0.002;
  b.sim_seconds = 0.15;
  const EvalSummary s = Summarize({a, b});
  EXPECT_EQ(s.episodes, 2);
  EXPECT_EQ(s.successes, 1);
  EXPECT_EQ(s.unstable_episodes, 1);
  EXPECT_DOUBLE_EQ(s.success_rate, 0.5);
  EXPECT_DOUBLE_EQ(s.mean_ticks, 200);
  EXPECT_DOUBLE_EQ(s.mean_success_ticks, 100);
  EXPECT_DOUBLE_EQ(s.waypoint_share, 40.0 / 400);
  EXPECT_DOUBLE_EQ(s.hold_share, 3.0 / 400);
  EXPECT_DOUBLE_EQ(s.latches, 1.5);
  EXPECT_DOUBLE_EQ(s.reached, 1.0);
  EXPECT_DOUBLE_EQ(s.timeouts, 0.5);
  EXPECT_DOUBLE_EQ(s.unsafe_rejections, 2.0);
  EXPECT_NEAR(s.control_ms_mean, 1.0, 1e-12);  // 0.4 s over 400 ticks
  EXPECT_NEAR(s.control_ms_max, 4.0, 1e-12);
  EXPECT_NEAR(s.sim_ms_mean, 0.5, 1e-12);
}

TEST(Summarize, NoEpisodesIsAllZero) {
  const EvalSummary s = Summarize({});
  EXPECT_EQ(s.episodes, 0);
  EXPECT_EQ(s.success_rate, 0.0);
}

}  // namespace
}  // namespace hydra::sim
