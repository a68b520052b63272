// `hydra-rt sim ...`: the simulation's subcommands (built with HYDRA_BUILD_SIM).
#pragma once

namespace CLI {
class App;
}

namespace hydra::sim {

// Registers `sim` and its subcommand `demos` (see sim_demos_command.cc).
void AddSimCommand(CLI::App* app, int* exit_code);

}  // namespace hydra::sim
