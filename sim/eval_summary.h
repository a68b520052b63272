// EvalSummary: what a batch of closed-loop episodes measured: the success
// rate with its 95% Wilson score interval, episode lengths, how the mode
// machine's waypoints fared, and the per-tick time of the control loop.
#pragma once

#include <string>
#include <vector>

#include "sim/closed_loop.h"

namespace hydra::sim {

struct Interval {
  double low = 0.0, high = 0.0;
};

// The 95% Wilson score interval of `successes` out of `n` (n > 0).
Interval WilsonInterval(int successes, int n);

struct EvalSummary {
  int episodes = 0;
  int successes = 0;
  int unstable_episodes = 0;  // ended by a physics instability (failures)
  double success_rate = 0.0;
  Interval success_95;
  double mean_ticks = 0.0;          // over all episodes
  double mean_success_ticks = 0.0;  // over successful ones (0 if none)
  double waypoint_share = 0.0;      // ticks commanded by the waypoint controller
  double hold_share = 0.0;          // ticks held (bad policy output)
  // Per episode: waypoints latched; releases reached / timed out / unsafe;
  // latches refused as unsafe by the segment check.
  double latches = 0.0, reached = 0.0, timeouts = 0.0, unsafe_releases = 0.0;
  double unsafe_rejections = 0.0;
  double control_ms_mean = 0.0, control_ms_max = 0.0;  // Policy::Step + ModeMachine::Tick
  double sim_ms_mean = 0.0;                            // TaskEnv::Step
};

EvalSummary Summarize(const std::vector<EpisodeResult>& episodes);

// One JSON object (no trailing newline).
std::string SummaryJson(const EvalSummary& s);

}  // namespace hydra::sim
