// Commands that a library linked into hydra-rt adds to it without main.cc
// naming them: the library registers its Add*Command from a static
// initializer (and is linked as an object library, so the linker keeps it),
//   const bool kRegistered = hydra::app::RegisterCommand(&AddSimCommand);
// and main() adds the registered commands after its own (sim/ adds `sim`).
#pragma once

namespace CLI {
class App;
}

namespace hydra::app {

// Registers one subcommand on `app` (see app/commands.h for exit_code).
using AddCommandFn = void (*)(CLI::App* app, int* exit_code);

// Adds `add` to the registered commands; returns true.
bool RegisterCommand(AddCommandFn add);

// Calls every registered AddCommandFn, in registration order.
void AddRegisteredCommands(CLI::App* app, int* exit_code);

}  // namespace hydra::app
