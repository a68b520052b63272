// hydra-rt sim demos --task T --demos N --seed S --out DIR
// Runs the scripted expert (sim/expert.h) on env seeds S, S+1, ..., S+N-1 of
// task T and writes each successful episode as DIR/demo_<k>.npz (k counting
// the written ones), the HYDRA authors' per-episode layout; failed attempts
// are dropped and counted. Prints demos written, the expert's success rate,
// mean episode length, the sparse/dense tick share and the seconds taken.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "app/command_registry.h"
#include "sim/demo_writer.h"
#include "sim/expert.h"
#include "sim/sim_command.h"
#include "sim/task_env.h"

namespace hydra::sim {
namespace {

struct DemosArgs {
  std::string task;
  int demos = 200;
  uint64_t seed = 0;
  std::string out;
};

int Demos(const DemosArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<TaskEnv> env;
  Status s = TaskEnv::Create(args.task, &env);
  if (!s.ok()) {
    std::fprintf(stderr, "hydra-rt sim demos: %s\n", s.message().c_str());
    return 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) {
    std::fprintf(stderr, "hydra-rt sim demos: cannot create %s: %s\n", args.out.c_str(),
                 ec.message().c_str());
    return 2;
  }
  int written = 0;
  long ticks = 0, dense = 0;
  for (int i = 0; i < args.demos; ++i) {
    ExpertEpisode ep;
    s = RunExpert(env.get(), args.seed + static_cast<uint64_t>(i), &ep);
    if (s.ok() && !ep.success) continue;
    if (s.ok()) s = WriteDemoNpz(args.out + "/demo_" + std::to_string(written) + ".npz", ep);
    if (!s.ok()) {
      std::fprintf(stderr, "hydra-rt sim demos: %s\n", s.message().c_str());
      return 2;
    }
    ++written;
    ticks += static_cast<long>(ep.ticks.size());
    dense += ep.dense_ticks;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %s: %d demos of task %s (env seeds %llu..%llu)\n", args.out.c_str(), written,
              args.task.c_str(), static_cast<unsigned long long>(args.seed),
              static_cast<unsigned long long>(args.seed + args.demos - 1));
  std::printf("expert success: %d/%d (%.1f%%), %d failed attempts dropped\n", written, args.demos,
              100.0 * written / args.demos, args.demos - written);
  if (written > 0) {
    std::printf("mean length: %.1f ticks (step limit %d); ticks sparse %.1f%%, dense %.1f%%\n",
                static_cast<double>(ticks) / written, env->step_limit(),
                100.0 * (ticks - dense) / ticks, 100.0 * dense / ticks);
  }
  std::printf("took %.1f s\n", seconds);
  return 0;
}

}  // namespace

void AddSimCommand(CLI::App* app, int* exit_code) {
  CLI::App* sim =
      app->add_subcommand("sim", "MuJoCo simulation tasks (sim/): demonstrations, evaluation");
  sim->require_subcommand(1);
  auto args = std::make_shared<DemosArgs>();
  CLI::App* cmd = sim->add_subcommand(
      "demos", "scripted expert demonstrations with clicks, one .npz per successful episode");
  cmd->add_option("--task", args->task, "transport or insert")
      ->required()
      ->check(CLI::IsMember(TaskNames()));
  cmd->add_option("--demos", args->demos, "episodes to attempt (env seeds SEED, SEED+1, ...)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--seed", args->seed, "first env seed")->capture_default_str();
  cmd->add_option("--out", args->out, "directory for demo_<k>.npz (created)")->required();
  cmd->callback([args, exit_code] { *exit_code = Demos(*args); });
  AddSimEvalCommand(sim, exit_code);
  cmd->footer(
      "Convert for training: python3 -m models.datasets.convert DIR demos.hdf5 "
      "--valid-fraction 0.1\n"
      "Exit codes: 0 success (even if the expert failed some attempts), 2 bad input or usage.");
}

namespace {
// hydra-rt's main() adds `sim` with its own commands (app/command_registry.h).
[[maybe_unused]] const bool kRegistered = app::RegisterCommand(&AddSimCommand);
}  // namespace

}  // namespace hydra::sim
