// hydra-rt: the one command-line tool. `hydra-rt --help` lists the subcommands.
#include <cstdio>
#include <string>

#include "app/cli.h"
#include "app/command_registry.h"
#include "app/commands.h"
#include "blob/blob_format.h"

int main(int argc, char** argv) {
  CLI::App app("Runs, checks and benchmarks HYDRA policy blobs.", "hydra-rt");
  app.set_version_flag("--version", "hydra-rt " HYDRA_RT_VERSION ", reads blob format versions " +
                                        std::to_string(hydra::blob::kMinVersion) + ".." +
                                        std::to_string(hydra::blob::kVersion));
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 success, 1 a check failed, 2 bad input or usage.\n"
      "`hydra-rt COMMAND --help` describes each command.");
  app.add_subcommand("help", "print this list")->callback([&app] {
    std::fputs(app.get_formatter()->make_help(&app, "hydra-rt", CLI::AppFormatMode::Normal).c_str(),
               stdout);
  });
  int exit_code = 0;
  hydra::tools::AddCheckCommand(&app, &exit_code);
  hydra::tools::AddRunCommand(&app, &exit_code);
  hydra::tools::AddInspectCommand(&app, &exit_code);
  hydra::tools::AddBenchCommand(&app, &exit_code);
  hydra::tools::AddSegmentCommand(&app, &exit_code);
  hydra::tools::AddPlotCommand(&app, &exit_code);
  hydra::app::AddRegisteredCommands(&app, &exit_code);  // sim/'s, when built
  return hydra::tools::RunCli(&app, argc, argv, &exit_code);
}
