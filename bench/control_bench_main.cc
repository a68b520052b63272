// control_bench [--boxes N] [--checks N] [--ticks N]: prints the control
// benchmark figures (bench/control_bench.h).
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "app/control_bench.h"

int main(int argc, char** argv) {
  hydra::bench::ControlBenchOptions options;
  for (int i = 1; i < argc; ++i) {
    int* field = !std::strcmp(argv[i], "--boxes")    ? &options.boxes
                 : !std::strcmp(argv[i], "--checks") ? &options.checks
                 : !std::strcmp(argv[i], "--ticks")  ? &options.ticks
                                                     : nullptr;
    char* end = nullptr;
    const long v = field != nullptr && i + 1 < argc ? std::strtol(argv[++i], &end, 10) : -1;
    if (field == nullptr || end == nullptr || *end != '\0' || v < 0 || v > 10000000) {
      std::fprintf(stderr, "usage: control_bench [--boxes N] [--checks N] [--ticks N]\n");
      return 2;
    }
    *field = static_cast<int>(v);
  }
  hydra::bench::ControlBenchResult r;
  const hydra::Status s = hydra::bench::RunControlBench(options, &r);
  if (!s.ok()) {
    std::fprintf(stderr, "control_bench: %s\n", s.message().c_str());
    return 1;
  }
  std::printf("control bench: %d boxes, %d gripper boxes, margin %.3g m\n", r.boxes,
              r.gripper_parts, r.margin);
  std::printf(
      "  segment check   %8.2f us mean  %8.2f us median  %8.2f us p99  (%d segments, %.0f%% "
      "unsafe)\n",
      r.check_us_mean, r.check_us_median, r.check_us_p99, r.checks, 100 * r.check_hit_fraction);
  std::printf(
      "  machine tick    %8.2f us mean  %8.2f us p99  (%d ticks, %.0f%% following, checker on)\n",
      r.tick_us_mean, r.tick_us_p99, r.ticks, 100 * r.tick_following_fraction);
  std::printf("  machine tick    %8.2f us mean  (no checker)\n", r.tick_us_mean_no_checker);
  return 0;
}
