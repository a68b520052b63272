// Opening files by path without blocking: a FIFO, directory, socket or device
// given where a file is expected is an error naming what it is, never an
// open() or read() that waits forever.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hydra/status.h"

namespace hydra {

// A read-only descriptor of the regular file at `path` and its size. The
// caller closes *fd. kNotFound when the path does not exist, kIoError when it
// cannot be opened or is not a regular file.
Status OpenRegularFile(const std::string& path, int* fd, uint64_t* size);

// The whole regular file at `path`; kInvalidArgument when it is larger than
// `max_bytes`.
Status ReadRegularFile(const std::string& path, uint64_t max_bytes, std::vector<uint8_t>* out);

}  // namespace hydra
