// `hydra-rt sim ...`: the simulation's subcommands (built with HYDRA_BUILD_SIM).
#pragma once

namespace CLI {
class App;
}

namespace hydra::sim {

// Registers `sim` and its subcommands `demos` (sim_demos_command.cc) and
// `eval` (sim_eval_command.cc); sim_demos_command.cc registers it with
// hydra-rt (app/command_registry.h).
void AddSimCommand(CLI::App* app, int* exit_code);

// Registers `eval` on the `sim` group.
void AddSimEvalCommand(CLI::App* sim, int* exit_code);

}  // namespace hydra::sim
