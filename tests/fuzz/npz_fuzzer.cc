// libFuzzer target: the npz reader.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "io/npz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::map<std::string, hydra::NpyArray> arrays;
  (void)hydra::ParseNpz("input.npz", std::vector<uint8_t>(data, data + size), "", &arrays);
  return 0;
}
