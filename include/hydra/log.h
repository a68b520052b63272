// The library's log: one callback, process-wide, that receives what the
// runtime reports (at load: the arena bytes, threads and the CPU level the
// kernels use). No callback (the default): nothing is reported. Every line
// goes through LogMessage, so more (per-op kernel choices) can be added
// without changing this interface.
#pragma once

#include <string_view>

#include "hydra/export.h"

namespace hydra {

enum class LogLevel { kInfo = 0, kWarning = 1 };

// `user` is passed back unchanged; `message` is one line without a newline,
// valid during the call. May be called from any thread that loads or runs a
// policy; the callback must be thread-safe.
using LogCallback = void (*)(LogLevel level, const char* message, void* user);

// Replaces the callback (nullptr: none). Not synchronized with a load
// running on another thread.
HYDRA_API void SetLogCallback(LogCallback callback, void* user);

// Sends one line to the callback, if any.
HYDRA_API void LogMessage(LogLevel level, std::string_view message);

}  // namespace hydra
