// libFuzzer target: the npz reader.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tools/npz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::map<std::string, hydra::tools::NpyArray> arrays;
  (void)hydra::tools::ParseNpz("input.npz", std::vector<uint8_t>(data, data + size), "", &arrays);
  return 0;
}
