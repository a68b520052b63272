// HYDRA_API marks the public API: the only symbols a shared libhydra_rt or
// libhydra_control exports (everything else is built with hidden visibility).
#pragma once

#if defined(__GNUC__) || defined(__clang__)
#define HYDRA_API __attribute__((visibility("default")))
#else
#define HYDRA_API
#endif
