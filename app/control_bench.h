// Control benchmark (`hydra-rt bench --control`, bench/control_bench):
// microseconds per segment check in a box scene and per ModeMachine tick.
// Prints nothing; the bench tools print the figures.
#pragma once

#include <cstdint>

#include "hydra/status.h"

namespace hydra::bench {

struct ControlBenchOptions {
  int boxes = 50;     // random boxes in a 2 m x 2 m x 0.5 m region
  int checks = 2000;  // random segments, up to 0.5 m and 1 rad
  int ticks = 5000;   // machine ticks, sparse waypoints mixed with dense ticks
  uint32_t seed = 1;
};

struct ControlBenchResult {
  int boxes = 0;
  int gripper_parts = 0;
  double margin = 0.0;
  int checks = 0;
  double check_us_mean = 0.0;
  double check_us_median = 0.0;
  double check_us_p99 = 0.0;
  double check_hit_fraction = 0.0;  // checks that were not free
  int ticks = 0;
  double tick_us_mean = 0.0;  // with the segment checker on the same scene
  double tick_us_p99 = 0.0;
  double tick_following_fraction = 0.0;  // ticks that commanded the controller
  double tick_us_mean_no_checker = 0.0;
};

Status RunControlBench(const ControlBenchOptions& options, ControlBenchResult* out);

}  // namespace hydra::bench
