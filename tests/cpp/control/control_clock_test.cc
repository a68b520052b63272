#include "hydra/control_clock.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace hydra {
namespace {

TEST(ControlClock, SteadyClockAdvancesMonotonically) {
  SteadyClock clock;
  const double a = clock.Now();
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const double b = clock.Now();
  EXPECT_GE(b - a, 0.004);
  EXPECT_LT(b - a, 5.0);
}

TEST(ControlClock, ManualClockReadsWhatItIsSetTo) {
  ManualClock clock(2.5);
  EXPECT_EQ(clock.Now(), 2.5);
  clock.Advance(0.25);
  EXPECT_EQ(clock.Now(), 2.75);
  clock.Set(-1.0);
  EXPECT_EQ(clock.Now(), -1.0);
}

}  // namespace
}  // namespace hydra
