// Status: the error value every fallible hydra-rt call returns.
// No hydra-rt function throws across this API; a non-ok Status carries a
// message naming what was wrong (field, tensor, key, value).
#pragma once

#include <string>
#include <utility>

#include "hydra/export.h"

namespace hydra {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,    // caller input is malformed (NaN, wrong size, bad flag)
  kCorrupt,            // a file's bytes disagree with its own format
  kUnsupported,        // well-formed, but this build cannot run it (version, dtype)
  kNotFound,           // a named thing (file, tensor, key) is absent
  kIoError,            // the OS refused (open, mmap, read)
  kFailedPrecondition  // the call is not valid in the object's current state
};

class HYDRA_API Status {
 public:
  Status() = default;  // ok
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// Name of a status code, e.g. "corrupt".
HYDRA_API const char* StatusCodeName(StatusCode code);

}  // namespace hydra
