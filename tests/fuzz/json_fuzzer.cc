// libFuzzer target: the JSON reader.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "util/json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hydra::json::Value v;
  (void)hydra::json::Parse(std::string_view(reinterpret_cast<const char*>(data), size), &v);
  return 0;
}
