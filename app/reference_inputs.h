// Per-tick observations for replay: from a parity reference file (the
// exporter's obs.<name> tensors), or synthetic seeded frames for benchmarks.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hydra/blob.h"
#include "hydra/model_config.h"
#include "hydra/observation.h"

namespace hydra::tools {

class ReferenceInputs {
 public:
  // Opens a "hydra-reference" file and checks its inputs against `config` and
  // its metadata JSON (ticks, reset ticks, input and output names) against
  // its tensors and `config`; a disagreement is kCorrupt, naming the field.
  static Status Open(const std::string& path, const ModelConfig& config,
                     std::unique_ptr<ReferenceInputs>* out);
  // The same checks on a blob already open; errors do not name a file.
  static Status FromBlob(std::unique_ptr<Blob> blob, const ModelConfig& config,
                         std::unique_ptr<ReferenceInputs>* out);
  // Seeded pseudo-random frames and low-dim values.
  static std::unique_ptr<ReferenceInputs> Synthetic(const ModelConfig& config, int ticks,
                                                    uint32_t seed);

  int ticks() const { return ticks_; }
  void Fill(int tick, Observation* obs) const;
  // Recorded output out.<name> as [ticks, width]; nullptr when absent.
  const TensorView* Output(const std::string& name) const;

 private:
  const ModelConfig* config_ = nullptr;
  int ticks_ = 0;
  std::unique_ptr<Blob> blob_;
  std::vector<const uint8_t*> frames_;  // per camera: [ticks, H, W, 3]
  std::vector<const float*> low_dim_;   // per input: [ticks, dim]
  std::vector<std::vector<uint8_t>> own_frames_;
  std::vector<std::vector<float>> own_low_dim_;
};

}  // namespace hydra::tools
