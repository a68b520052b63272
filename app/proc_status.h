// One field of /proc/self/status in KiB (VmRSS: the resident set now, VmHWM:
// its peak), or -1 when it cannot be read.
#pragma once

#include <cstdio>
#include <cstring>

namespace hydra::tools {

inline long ProcStatusKiB(const char* field) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return -1;
  char line[256];
  long kib = -1;
  const size_t n = std::strlen(field);
  while (std::fgets(line, sizeof line, f) != nullptr)
    if (std::strncmp(line, field, n) == 0 && line[n] == ':' &&
        std::sscanf(line + n + 1, "%ld", &kib) == 1)
      break;
  std::fclose(f);
  return kib;
}

}  // namespace hydra::tools
