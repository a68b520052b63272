#pragma once

#include "hydra/status.h"

// Returns the Status of `expr` from the calling function when it is not ok.
#define HYDRA_RETURN_IF_ERROR(expr)                \
  do {                                             \
    ::hydra::Status hydra_status_ = (expr);        \
    if (!hydra_status_.ok()) return hydra_status_; \
  } while (0)
