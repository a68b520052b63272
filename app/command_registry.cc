#include "app/command_registry.h"

#include <vector>

namespace hydra::app {
namespace {

// A function-local static: registrations run from other files' static
// initializers, in no particular order relative to this file's.
std::vector<AddCommandFn>& Registered() {
  static std::vector<AddCommandFn> commands;
  return commands;
}

}  // namespace

bool RegisterCommand(AddCommandFn add) {
  Registered().push_back(add);
  return true;
}

void AddRegisteredCommands(CLI::App* app, int* exit_code) {
  for (AddCommandFn add : Registered()) add(app, exit_code);
}

}  // namespace hydra::app
