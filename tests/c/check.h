/* CHECK macros for the C tests: a failed check prints its place and counts
 * in `failures`; main() returns non-zero when any failed. */
#ifndef HYDRA_TESTS_C_CHECK_H_
#define HYDRA_TESTS_C_CHECK_H_

#include <stdio.h>
#include <string.h>

#include "hydra/c_api.h"

static int failures = 0;

#define CHECK(cond)                                                            \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                              \
    }                                                                          \
  } while (0)

/* A call that must succeed; on failure prints the last error. */
#define CHECK_OK(call)                                                    \
  do {                                                                    \
    hydra_status check_ok_status_ = (call);                               \
    if (check_ok_status_ != HYDRA_OK) {                                   \
      fprintf(stderr, "%s:%d: %s -> %s: %s\n", __FILE__, __LINE__, #call, \
              hydra_status_name(check_ok_status_), hydra_last_error());   \
      ++failures;                                                         \
    }                                                                     \
  } while (0)

/* A call that must fail with `code` and an error message containing `text`. */
#define CHECK_FAILS(call, code, text)                                                          \
  do {                                                                                         \
    hydra_status check_fails_status_ = (call);                                                 \
    if (check_fails_status_ != (code) || strstr(hydra_last_error(), (text)) == NULL) {         \
      fprintf(stderr, "%s:%d: %s -> %s \"%s\", expected %s with \"%s\"\n", __FILE__, __LINE__, \
              #call, hydra_status_name(check_fails_status_), hydra_last_error(),               \
              hydra_status_name(code), (text));                                                \
      ++failures;                                                                              \
    }                                                                                          \
  } while (0)

#endif /* HYDRA_TESTS_C_CHECK_H_ */
