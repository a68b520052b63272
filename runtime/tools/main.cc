// hydra-rt: the one command-line tool. `hydra-rt help` lists the subcommands.
#include <cstdio>
#include <cstring>

#include "tools/commands.h"

namespace {

struct Command {
  const char* name;
  int (*run)(int argc, char** argv);
  const char* help;
};

const Command kCommands[] = {
    {"check", hydra::tools::CheckCommand,
     "check MODEL REFERENCE  replay a reference, report parity"},
    {"run", hydra::tools::RunCommand,
     "run MODEL --observations OBS.npz --out OUT.npz  per-tick outputs of a recorded episode"},
    {"inspect", hydra::tools::InspectCommand,
     "inspect MODEL  config, tensors (dtype, shape, bytes) and the accuracy table"},
    {"bench", hydra::tools::BenchCommand,
     "bench [MODEL] [--reference REF] [--ticks N] [--threads T] [--control] [--peak] [--json]"},
    {"segment", hydra::tools::SegmentCommand,
     "segment SCENE --from x y z qx qy qz qw --to x y z qx qy qz qw [--margin M]"},
};

int Usage(FILE* f) {
  std::fprintf(f, "usage: hydra-rt <command> [args]\n\ncommands:\n");
  for (const Command& c : kCommands) std::fprintf(f, "  %s\n", c.help);
  return f == stderr ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return Usage(stderr);
  if (!std::strcmp(argv[1], "help") || !std::strcmp(argv[1], "--help")) return Usage(stdout);
  for (const Command& c : kCommands)
    if (!std::strcmp(argv[1], c.name)) return c.run(argc - 1, argv + 1);
  std::fprintf(stderr, "hydra-rt: unknown command '%s'\n", argv[1]);
  return Usage(stderr);
}
