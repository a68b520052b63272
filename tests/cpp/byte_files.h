// Whole files as bytes, and a temporary path per test (ctest runs the tests
// of one binary in parallel, so two tests must never share a file).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace hydra::testing {

using Bytes = std::vector<uint8_t>;

inline Bytes ReadBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(f), {});
}

inline void WriteBytes(const std::string& path, const Bytes& b) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), b.size());
}

// TempDir()/hydra_<suite>.<test><suffix>.
inline std::string TempPath(const std::string& suffix) {
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "/hydra_" + test->test_suite_name() + "." + test->name() + suffix;
}

}  // namespace hydra::testing
