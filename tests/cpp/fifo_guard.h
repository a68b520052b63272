// Feeding a named pipe (FIFO) where a file is expected, without letting a
// reader that blocks on it hang the test.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <future>
#include <string>

#include "hydra/status.h"

namespace hydra::testing {

// Makes a FIFO at `path` with no writer and returns `read(path)`. When the
// call is still blocked after 5 s the test fails and a writer opens and
// closes the FIFO, which releases it.
inline Status ReadFromFifo(const std::string& path,
                           const std::function<Status(const std::string&)>& read) {
  std::remove(path.c_str());
  EXPECT_EQ(mkfifo(path.c_str(), 0600), 0) << path;
  std::future<Status> result = std::async(std::launch::async, read, path);
  if (result.wait_for(std::chrono::seconds(5)) == std::future_status::timeout) {
    ADD_FAILURE() << "reading the FIFO " << path << " blocked";
    const int writer = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
    if (writer >= 0) ::close(writer);
  }
  Status s = result.get();
  std::remove(path.c_str());
  return s;
}

}  // namespace hydra::testing
