// Subcommands of the hydra-rt tool. Each Add*Command registers one on `app`
// (CLI11); when it is the subcommand given, its callback runs it and stores
// the process exit code in *exit_code: 0 success, 1 a check failed (e.g.
// parity mismatch), 2 bad input or usage. Each one's --help says which it uses.
#pragma once

namespace CLI {
class App;
}

namespace hydra::tools {

void AddCheckCommand(CLI::App* app, int* exit_code);
void AddRunCommand(CLI::App* app, int* exit_code);
void AddInspectCommand(CLI::App* app, int* exit_code);
void AddBenchCommand(CLI::App* app, int* exit_code);
void AddSegmentCommand(CLI::App* app, int* exit_code);
void AddPlotCommand(CLI::App* app, int* exit_code);

}  // namespace hydra::tools
