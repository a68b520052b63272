// Paths of the blobs tests/make_fixtures.py exports before the C++ tests run.
#pragma once

#include <string>

namespace hydra::testing {

inline std::string Fixture(const std::string& name) {
  return std::string(HYDRA_FIXTURE_DIR) + "/" + name;
}

}  // namespace hydra::testing
