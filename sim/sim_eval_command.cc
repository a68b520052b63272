// hydra-rt sim eval BLOB... --task T [--episodes N] [--seed S] [--threads N]
//                  [--action-noise STD] [--push-tick T --push-velocity X,Y,Z]
//                  [--no-check] [--margin M] [--timeout S]
//                  [--events EVENTS.jsonl] [--json SUMMARY.jsonl]
//
// Closed-loop evaluation (sim/closed_loop.h): every blob runs the same seeded
// episodes (seeds S .. S+N-1) of the task, and one table row per blob gives
// the success rate with its 95% interval, episode lengths, waypoint latches
// and how they ended, episodes voided by a physics instability (failures,
// each named on a line of its own), and the control loop's per-tick time. --events writes
// the first blob's first episode, one io/event_json.h line per tick with
// the object's position, for `hydra-rt plot`.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <CLI/CLI.hpp>

#include "hydra/policy.h"
#include "io/event_json.h"
#include "sim/closed_loop.h"
#include "sim/eval_summary.h"
#include "sim/sim_command.h"
#include "app/cli.h"

namespace hydra::sim {
namespace {

struct EvalArgs {
  std::vector<std::string> blobs;
  std::string task, events, json;
  int episodes = 50;
  uint64_t seed = 1000000;  // demos use seeds from 0
  int threads = 1;
  bool no_check = false;
  double margin = 0.0, timeout_s = 5.0;
  Perturbation perturbation;
};

struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<FILE, FileCloser>;

int Fail(const std::string& what) {
  std::fprintf(stderr, "hydra-rt sim eval: %s\n", what.c_str());
  return 2;
}

std::string PerturbationText(const Perturbation& p) {
  std::string s;
  char buf[128];
  if (p.action_noise_std > 0) {
    std::snprintf(buf, sizeof buf, "action noise %.4g m", p.action_noise_std);
    s += buf;
  }
  if (p.push_tick >= 0) {
    std::snprintf(buf, sizeof buf, "%spush (%.3g, %.3g, %.3g) m/s at tick %d",
                  s.empty() ? "" : ", ", p.push_velocity[0], p.push_velocity[1], p.push_velocity[2],
                  p.push_tick);
    s += buf;
  }
  return s.empty() ? "none" : s;
}

void PrintHeader() {
  std::printf("%-28s %5s %8s %15s %6s %7s %7s %6s %6s %6s %6s %9s %8s %8s\n", "blob", "eps",
              "success", "95% interval", "unstab", "ticks", "latch", "reach", "tmout", "unsRel",
              "unsRej", "ctrl ms", "max ms", "sim ms");
}

void PrintRow(const std::string& blob, const EvalSummary& s) {
  std::string name = blob.substr(blob.find_last_of('/') + 1);
  if (name.size() > 28) name = "..." + name.substr(name.size() - 25);
  std::printf(
      "%-28s %5d %7.1f%% [%5.1f%%, %5.1f%%] %6d %7.1f %7.2f %6.2f %6.2f %6.2f %6.2f %9.3f %8.3f "
      "%8.3f\n",
      name.c_str(), s.episodes, 100 * s.success_rate, 100 * s.success_95.low,
      100 * s.success_95.high, s.unstable_episodes, s.mean_ticks, s.latches, s.reached, s.timeouts,
      s.unsafe_releases, s.unsafe_rejections, s.control_ms_mean, s.control_ms_max, s.sim_ms_mean);
  std::fflush(stdout);
}

// Writes one event line per tick of an episode.
TickObserver EventWriter(FILE* file, const std::string& path) {
  return [file, path](const TickRecord& r) {
    const std::array<double, 3> object = {r.observation->object[0], r.observation->object[1],
                                          r.observation->object[2]};
    const std::string line = TickEventJson(r.tick, r.observation->ee, *r.result, &object);
    if (std::fprintf(file, "%s\n", line.c_str()) < 0)
      return Status(StatusCode::kIoError, "cannot write " + path);
    return Status::Ok();
  };
}

int Eval(const EvalArgs& args) {
  std::unique_ptr<TaskEnv> env;
  Status s = TaskEnv::Create(args.task, &env);
  if (!s.ok()) return Fail(s.message());
  ClosedLoopOptions options;
  options.check_segments = !args.no_check;
  options.margin = args.margin;
  options.machine.timeout_s = args.timeout_s;
  // Every blob is loaded and fitted to the task before any episode runs.
  std::vector<std::unique_ptr<Policy>> policies(args.blobs.size());
  std::vector<std::unique_ptr<ClosedLoop>> loops(args.blobs.size());
  for (size_t b = 0; b < args.blobs.size(); ++b) {
    PolicyOptions policy_options;
    policy_options.threads = args.threads;
    s = Policy::Load(args.blobs[b], policy_options, &policies[b]);
    if (s.ok()) s = ClosedLoop::Create(policies[b].get(), env.get(), options, &loops[b]);
    if (!s.ok()) return Fail(args.blobs[b] + ": " + s.message());
  }
  File events, json;
  if (!args.events.empty() && !(events = File(std::fopen(args.events.c_str(), "w"))))
    return Fail("cannot write " + args.events);
  if (!args.json.empty() && !(json = File(std::fopen(args.json.c_str(), "w"))))
    return Fail("cannot write " + args.json);
  std::printf(
      "task %s: %d episodes per blob, seeds %llu..%llu, step limit %d, perturbation: %s, "
      "segment check: %s\n",
      env->name().c_str(), args.episodes, static_cast<unsigned long long>(args.seed),
      static_cast<unsigned long long>(args.seed + args.episodes - 1), env->step_limit(),
      PerturbationText(args.perturbation).c_str(), args.no_check ? "off" : "on");
  PrintHeader();
  for (size_t b = 0; b < args.blobs.size(); ++b) {
    const std::string& blob = args.blobs[b];
    std::vector<EpisodeResult> results(static_cast<size_t>(args.episodes));
    for (int i = 0; i < args.episodes; ++i) {
      const bool log = events && b == 0 && i == 0;
      s = loops[b]->RunEpisode(args.seed + i, args.perturbation, &results[i],
                               log ? EventWriter(events.get(), args.events) : TickObserver());
      if (!s.ok())
        return Fail(blob + ": episode seed " + std::to_string(args.seed + i) + ": " + s.message());
    }
    const EvalSummary summary = Summarize(results);
    PrintRow(blob, summary);
    for (const EpisodeResult& r : results)
      if (r.unstable)
        std::printf("  unstable: seed %llu: %s\n", static_cast<unsigned long long>(r.seed),
                    r.instability.c_str());
    if (json) {
      std::string line = SummaryJson(summary);
      line.pop_back();
      line += ", \"task\": " + JsonString(env->name()) + ", \"blob\": " + JsonString(blob) +
              ", \"perturbation\": " + JsonString(PerturbationText(args.perturbation)) +
              ", \"first_seed\": " + std::to_string(args.seed) +
              ", \"mujoco_version\": " + JsonString(mj_versionString()) + ", \"success_seeds\": [";
      bool first = true;
      for (const EpisodeResult& r : results) {
        if (!r.success) continue;
        line += (first ? "" : ", ") + std::to_string(r.seed);
        first = false;
      }
      line += "]}";
      if (std::fprintf(json.get(), "%s\n", line.c_str()) < 0)
        return Fail("cannot write " + args.json);
    }
  }
  if (events) {
    if (std::fclose(events.release()) != 0) return Fail("cannot write " + args.events);
    std::printf("wrote %s: the first episode's tick events (hydra-rt plot draws them)\n",
                args.events.c_str());
  }
  if (json && std::fclose(json.release()) != 0) return Fail("cannot write " + args.json);
  return 0;
}

}  // namespace

void AddSimEvalCommand(CLI::App* sim, int* exit_code) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = sim->add_subcommand(
      "eval", "closed-loop success of policy blobs on a simulated task (same seeds for each)");
  cmd->add_option("BLOB", args->blobs, "policy blobs (.hblob), low-dim inputs")->required();
  cmd->add_option("--task", args->task, "task name")->required();
  cmd->add_option("--episodes", args->episodes, "episodes per blob")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", args->seed, "first episode seed (keep it clear of the demos' seeds)")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "policy threads")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->add_option("--action-noise", args->perturbation.action_noise_std,
                  "Gaussian noise (m, std) added to every commanded position delta")
      ->check(tools::FiniteNumber(0.0));
  CLI::Option* push_tick =
      cmd->add_option("--push-tick", args->perturbation.push_tick, "push the object on this tick")
          ->check(CLI::Range(0, 1000000));
  cmd->add_option("--push-velocity", args->perturbation.push_velocity,
                  "velocity (m/s) the push adds to the object")
      ->delimiter(',')
      ->needs(push_tick);
  cmd->add_flag("--no-check", args->no_check, "no segment check of waypoint paths");
  cmd->add_option("--margin", args->margin, "segment checker safety margin (m)")
      ->capture_default_str()
      ->check(tools::FiniteNumber(0.0));
  cmd->add_option("--timeout", args->timeout_s, "waypoint timeout (control seconds)")
      ->capture_default_str()
      ->check(tools::FiniteNumber(1e-6));
  cmd->add_option("--events", args->events,
                  "write the first blob's first episode as tick events (JSON lines) here");
  cmd->add_option("--json", args->json,
                  "write one JSON summary line per blob here (with the seeds that succeeded)");
  cmd->callback([args, exit_code] { *exit_code = Eval(*args); });
  cmd->footer(
      "Columns: success rate and its 95% Wilson interval; mean ticks per episode; per episode, "
      "waypoints latched, released reached / on timeout / as unsafe, and latches refused as "
      "unsafe by the segment check; episodes ended by a physics instability (MuJoCo reset its "
      "state: counted as failures); mean and max ms per tick of Policy::Step + "
      "ModeMachine::Tick; ms per sim step.\n"
      "Exit codes: 0 success (whatever the success rate), 2 bad input or usage.");
}

}  // namespace hydra::sim
