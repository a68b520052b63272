// Subcommands of the hydra-rt tool. Each returns the process exit code:
// 0 success, 1 a check failed (e.g. parity mismatch), 2 bad input or usage.
#pragma once

namespace hydra::tools {

int CheckCommand(int argc, char** argv);
int RunCommand(int argc, char** argv);
int InspectCommand(int argc, char** argv);
int BenchCommand(int argc, char** argv);
int SegmentCommand(int argc, char** argv);

}  // namespace hydra::tools
