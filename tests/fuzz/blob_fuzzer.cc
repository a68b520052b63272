// libFuzzer target: the blob reader, then the config and the step program
// built from it. The harness re-seals the CRC so mutations reach the checks
// behind the checksum.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "blob_seal.h"
#include "hydra/blob.h"
#include "net/program.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  hydra::testing::Reseal(bytes);
  std::unique_ptr<hydra::Blob> blob;
  if (!hydra::Blob::FromMemory(bytes.data(), bytes.size(), &blob).ok()) return 0;
  hydra::ModelConfig config;
  if (!hydra::ModelConfig::FromJson(blob->config_json(), &config).ok()) return 0;
  hydra::Program program;
  (void)hydra::BuildProgram(config, *blob, hydra::ProgramOptions{}, &program);
  return 0;
}
