// One evaluator per op kind and weight precision, fast or reference, chosen
// once at load; a step runs the program as a flat list of calls.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "hydra/model_config.h"
#include "hydra/observation.h"
#include "net/program.h"
#include "util/worker_pool.h"

namespace hydra {

// What an op reads and writes during one step besides its parameters.
struct StepContext {
  const ModelConfig* config = nullptr;
  const Observation* obs = nullptr;
  WorkerPool* pool = nullptr;
  const KernelTable* kernels = nullptr;  // the fast kernels' variants
  uint8_t* arena = nullptr;
  const size_t* offsets = nullptr;  // per arena buffer, bytes
  float* h = nullptr;               // LSTM state, layers x hidden
  float* c = nullptr;

  float* Floats(const Slot& s) const {
    if (s.buffer == Slot::kLstmH) return h + s.offset;
    return reinterpret_cast<float*>(arena + offsets[s.buffer]) + s.offset;
  }
  uint8_t* Bytes(const Slot& s) const { return reinterpret_cast<uint8_t*>(Floats(s)); }
};

using Evaluator = void (*)(const Op& op, const StepContext& ctx);

// The evaluator for `op`: its kind, its weights' precision, and `reference`
// (plain-loop kernels) or the fast kernels split over ctx.pool (a conv's
// kernel was chosen with its weights' layout, ConvOp::kernel).
Evaluator ChooseEvaluator(const Op& op, bool reference);
// What runs `op`, e.g. "conv f32 winograd (avx512)" or "lstm f16 (avx2)".
std::string KernelDescription(const Op& op, bool reference, const KernelTable& k);

}  // namespace hydra
