// libFuzzer target: the reference reader (blob container, metadata and
// tensors against a fixed policy config: tests/fixtures/tiny.json). The
// harness re-seals the CRC.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "blob_seal.h"
#include "hydra/blob.h"
#include "tiny_config.h"
#include "app/reference_inputs.h"

namespace {

const hydra::ModelConfig& TinyConfig() {
  static const hydra::ModelConfig config = [] {
    hydra::ModelConfig c;
    const hydra::Status s = hydra::ModelConfig::FromJson(kTinyConfig, &c);
    if (!s.ok()) __builtin_trap();
    return c;
  }();
  return config;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  hydra::testing::Reseal(bytes);
  std::unique_ptr<hydra::Blob> blob;
  if (!hydra::Blob::FromMemory(bytes.data(), bytes.size(), &blob).ok()) return 0;
  std::unique_ptr<hydra::tools::ReferenceInputs> ref;
  (void)hydra::tools::ReferenceInputs::FromBlob(std::move(blob), TinyConfig(), &ref);
  return 0;
}
