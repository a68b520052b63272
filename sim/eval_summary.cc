#include "sim/eval_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hydra::sim {

Interval WilsonInterval(int successes, int n) {
  constexpr double z = 1.959963984540054;  // the 97.5% normal quantile
  const double p = static_cast<double>(successes) / n;
  const double z2n = z * z / n;
  const double centre = (p + z2n / 2) / (1 + z2n);
  const double half = z * std::sqrt(p * (1 - p) / n + z2n / (4 * n)) / (1 + z2n);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

EvalSummary Summarize(const std::vector<EpisodeResult>& episodes) {
  EvalSummary s;
  s.episodes = static_cast<int>(episodes.size());
  if (episodes.empty()) return s;
  double ticks = 0, success_ticks = 0, waypoint = 0, hold = 0, control = 0, sim = 0;
  for (const EpisodeResult& e : episodes) {
    s.successes += e.success;
    s.unstable_episodes += e.unstable;
    ticks += e.ticks;
    success_ticks += e.success ? e.ticks : 0;
    waypoint += e.waypoint_ticks;
    hold += e.hold_ticks;
    s.latches += e.latches;
    s.reached += e.reached;
    s.timeouts += e.timeouts;
    s.unsafe_releases += e.unsafe_releases;
    s.unsafe_rejections += e.unsafe_rejections;
    control += e.control_seconds;
    sim += e.sim_seconds;
    s.control_ms_max = std::max(s.control_ms_max, 1e3 * e.max_control_seconds);
  }
  const double n = s.episodes;
  s.success_rate = s.successes / n;
  s.success_95 = WilsonInterval(s.successes, s.episodes);
  s.mean_ticks = ticks / n;
  s.mean_success_ticks = s.successes ? success_ticks / s.successes : 0.0;
  s.waypoint_share = ticks > 0 ? waypoint / ticks : 0.0;
  s.hold_share = ticks > 0 ? hold / ticks : 0.0;
  for (double* v : {&s.latches, &s.reached, &s.timeouts, &s.unsafe_releases, &s.unsafe_rejections})
    *v /= n;
  s.control_ms_mean = ticks > 0 ? 1e3 * control / ticks : 0.0;
  s.sim_ms_mean = ticks > 0 ? 1e3 * sim / ticks : 0.0;
  return s;
}

std::string SummaryJson(const EvalSummary& s) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "{\"episodes\": %d, \"successes\": %d, \"unstable_episodes\": %d, "
                "\"success_rate\": %.4f, "
                "\"success_95\": [%.4f, %.4f], \"mean_ticks\": %.2f, \"mean_success_ticks\": %.2f, "
                "\"waypoint_share\": %.4f, \"hold_share\": %.4f, \"latches\": %.3f, "
                "\"reached\": %.3f, \"timeouts\": %.3f, \"unsafe_releases\": %.3f, "
                "\"unsafe_rejections\": %.3f, \"control_ms_mean\": %.4f, \"control_ms_max\": %.4f, "
                "\"sim_ms_mean\": %.4f}",
                s.episodes, s.successes, s.unstable_episodes, s.success_rate, s.success_95.low,
                s.success_95.high, s.mean_ticks, s.mean_success_ticks, s.waypoint_share,
                s.hold_share, s.latches, s.reached, s.timeouts, s.unsafe_releases,
                s.unsafe_rejections, s.control_ms_mean, s.control_ms_max, s.sim_ms_mean);
  return buf;
}

}  // namespace hydra::sim
