// soak_bench: a long run of one policy, twice: as loaded by default, then
// with its weights, arena and state mlock()ed and its threads pinned to CPUs
// (PolicyOptions::lock_memory, pin_first_cpu; the caller pins itself to
// --pin). Per run: per-tick latency p50 / p99 / p99.9 / max, the ticks that
// overran each control period, and the resident set sampled through the run
// (it must stay flat); across runs: every tick's outputs bitwise identical.
//
//   soak_bench MODEL [--reference REF] [--ticks N] [--threads T] [--pin CPU]
//              [--periods-ms 100,20]
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "hydra/policy.h"
#include "app/proc_status.h"
#include "app/reference_inputs.h"
#include "util/status_macros.h"

namespace hydra::bench {
namespace {

// FNV-1a over the bytes of one tick's outputs.
uint64_t Hash(const PolicyOutput& o) {
  uint64_t h = 1469598103934665603ull;
  auto add = [&h](const void* p, size_t n) {
    for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<const uint8_t*>(p)[i]) * 1099511628211ull;
  };
  add(o.action.data(), sizeof(float) * o.action_dim);
  add(o.mode_logits.data(), sizeof(o.mode_logits));
  add(o.waypoint_position.data(), sizeof(o.waypoint_position));
  add(o.waypoint_quat_xyzw.data(), sizeof(o.waypoint_quat_xyzw));
  return h;
}

struct Run {
  std::vector<double> seconds;
  std::vector<uint64_t> hashes;
  long rss_first = 0, rss_max = 0, rss_last = 0;  // KiB, sampled after the first 1% of ticks
};

Status Soak(const std::string& model, const std::string& reference, int ticks,
            const PolicyOptions& options, Run* run) {
  std::unique_ptr<Policy> policy;
  HYDRA_RETURN_IF_ERROR(Policy::Load(model, options, &policy));
  std::unique_ptr<tools::ReferenceInputs> inputs;
  if (reference.empty())
    inputs = tools::ReferenceInputs::Synthetic(policy->config(), 16, 1234);
  else
    HYDRA_RETURN_IF_ERROR(tools::ReferenceInputs::Open(reference, policy->config(), &inputs));
  run->seconds.assign(ticks, 0.0);
  run->hashes.assign(ticks, 0);
  const int sample_every = std::max(1, ticks / 200), settle = ticks / 100;
  Observation obs;
  PolicyOutput out;
  for (int t = 0; t < ticks; ++t) {
    inputs->Fill(t % inputs->ticks(), &obs);
    const auto t0 = std::chrono::steady_clock::now();
    const Status s = policy->Step(obs, &out);
    run->seconds[t] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!s.ok()) return Status(s.code(), "tick " + std::to_string(t) + ": " + s.message());
    run->hashes[t] = Hash(out);
    if (t >= settle && (t - settle) % sample_every == 0) {
      const long rss = tools::ProcStatusKiB("VmRSS");
      if (run->rss_first == 0) run->rss_first = rss;
      run->rss_max = std::max(run->rss_max, rss);
      run->rss_last = rss;
    }
  }
  return Status::Ok();
}

void Report(const char* name, const Run& r, const std::vector<double>& periods_ms) {
  std::vector<double> s = r.seconds;
  std::sort(s.begin(), s.end());
  auto at = [&s](double q) { return 1e3 * s[std::min(s.size() - 1, size_t(q * (s.size() - 1)))]; };
  std::printf("%-22s p50 %8.3f  p99 %8.3f  p99.9 %8.3f  max %8.3f ms", name, at(0.5), at(0.99),
              at(0.999), 1e3 * s.back());
  for (double p : periods_ms) {
    const size_t over = s.end() - std::upper_bound(s.begin(), s.end(), p * 1e-3);
    std::printf("  over %.0f ms: %zu", p, over);
  }
  std::printf("\n%-22s resident %.1f MiB after 1%% of the ticks, max %.1f, last %.1f MiB\n", "",
              r.rss_first / 1024.0, r.rss_max / 1024.0, r.rss_last / 1024.0);
}

bool ParsePeriods(const char* text, std::vector<double>* out) {
  out->clear();
  for (const char* p = text; *p;) {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p || !(v > 0)) return false;
    out->push_back(v);
    p = *end == ',' ? end + 1 : end;
    if (*end != ',' && *end != '\0') return false;
  }
  return !out->empty();
}

int Main(int argc, char** argv) {
  std::string model, reference;
  int ticks = 10000, threads = 1, pin = 0;
  std::vector<double> periods{100, 20};
  bool ok = true;
  for (int i = 1; i < argc && ok; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--reference") && has_value) {
      reference = argv[++i];
    } else if (!std::strcmp(argv[i], "--ticks") && has_value) {
      ticks = std::atoi(argv[++i]);
      ok = ticks >= 100;
    } else if (!std::strcmp(argv[i], "--threads") && has_value) {
      threads = std::atoi(argv[++i]);
      ok = threads >= 1;
    } else if (!std::strcmp(argv[i], "--pin") && has_value) {
      pin = std::atoi(argv[++i]);
      ok = pin >= 0;
    } else if (!std::strcmp(argv[i], "--periods-ms") && has_value) {
      ok = ParsePeriods(argv[++i], &periods);
    } else if (argv[i][0] != '-' && model.empty()) {
      model = argv[i];
    } else {
      ok = false;
    }
  }
  if (!ok || model.empty()) {
    std::fprintf(stderr,
                 "usage: soak_bench MODEL [--reference REF] [--ticks N>=100] [--threads T] "
                 "[--pin CPU] [--periods-ms 100,20]\n");
    return 2;
  }
  PolicyOptions plain;
  plain.threads = threads;
  PolicyOptions locked = plain;
  locked.lock_memory = true;
  locked.pin_first_cpu = pin;
  Run runs[2];
  for (int k = 0; k < 2; ++k) {
    if (k == 1) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(pin, &set);
      pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    }
    const Status s = Soak(model, reference, ticks, k ? locked : plain, &runs[k]);
    if (!s.ok()) {
      std::fprintf(stderr, "soak_bench: %s\n", s.message().c_str());
      return 1;
    }
  }
  std::printf("soak_bench %s: %d ticks, %d thread(s), twice\n", model.c_str(), ticks, threads);
  Report("default", runs[0], periods);
  Report("mlock + pinned", runs[1], periods);
  size_t differ = 0;
  for (int t = 0; t < ticks; ++t) differ += runs[0].hashes[t] != runs[1].hashes[t];
  std::printf("outputs of the two runs: %zu of %d ticks differ\n", differ, ticks);
  return differ == 0 ? 0 : 1;
}

}  // namespace
}  // namespace hydra::bench

int main(int argc, char** argv) { return hydra::bench::Main(argc, argv); }
