/* hydra-rt's version: the macros for the headers a program compiled against,
 * hydra::Version() (hydra_rt, hydra_control) and hydra_version() (the C API,
 * hydra_c) for the library it runs with. The top-level CMakeLists.txt reads
 * the project version from here. C and C++. */
#ifndef HYDRA_VERSION_H_
#define HYDRA_VERSION_H_

#include "hydra/export.h"

#define HYDRA_VERSION_MAJOR 0
#define HYDRA_VERSION_MINOR 1
#define HYDRA_VERSION_PATCH 0
#define HYDRA_VERSION_STRING "0.1.0"
/* MAJOR * 10000 + MINOR * 100 + PATCH, for #if comparisons. */
#define HYDRA_VERSION_NUMBER \
  (HYDRA_VERSION_MAJOR * 10000 + HYDRA_VERSION_MINOR * 100 + HYDRA_VERSION_PATCH)

#ifdef __cplusplus
extern "C" {
#endif

/* The C API library's version, "MAJOR.MINOR.PATCH". */
HYDRA_API const char* hydra_version(void);

#ifdef __cplusplus
}  // extern "C"

namespace hydra {
// The runtime library's version, "MAJOR.MINOR.PATCH".
HYDRA_API const char* Version();
}  // namespace hydra
#endif

#endif /* HYDRA_VERSION_H_ */
