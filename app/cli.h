// The hydra-rt command line (CLI11): each subcommand registers itself on the
// app with an Add*Command function (commands.h) and RunCli parses and runs.
#pragma once

#include <CLI/CLI.hpp>

namespace hydra::tools {

// Parses argv (argv[0] the program) against `app` and runs the subcommand
// given, whose callback stores its exit code in *exit_code. Returns that
// code; 0 after printing --help or --version; 2 after printing a one-line
// usage error to stderr.
int RunCli(CLI::App* app, int argc, char** argv, const int* exit_code);

// Accepts a finite number >= min ("'x' is not a finite number" otherwise).
CLI::Validator FiniteNumber(double min);

}  // namespace hydra::tools
