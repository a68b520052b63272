// libFuzzer target: the scene parser, and the segment checker built from a
// scene that parses.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include "hydra/scene.h"
#include "hydra/segment_checker.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hydra::Scene scene;
  if (!hydra::ParseScene(std::string_view(reinterpret_cast<const char*>(data), size), &scene).ok())
    return 0;
  std::unique_ptr<hydra::SegmentChecker> checker;
  (void)hydra::SegmentChecker::Create(scene, {}, &checker);
  return 0;
}
