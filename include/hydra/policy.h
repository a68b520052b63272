// Policy: a HYDRA policy loaded from a blob, stepped once per control tick.
//
//   std::unique_ptr<hydra::Policy> policy;
//   hydra::Status s = hydra::Policy::Load("model.hblob", {}, &policy);
//   hydra::Observation obs;   // frames + low-dim, indexed as in config()
//   hydra::PolicyOutput out;
//   s = policy->Step(obs, &out);
//
// Load() maps the blob, validates it (see blob.h), checks every tensor
// against the config, builds the step program, plans one arena for all
// activations and starts the worker threads. Step() allocates no heap
// memory, takes no lock and creates no thread. The LSTM state lives in the Policy and is reset to
// zeros when tick() % config().reset_every == 0, as in training.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hydra/blob.h"
#include "hydra/model_config.h"
#include "hydra/observation.h"
#include "hydra/policy_output.h"
#include "hydra/status.h"

namespace hydra {

struct Op;
struct Program;
class WorkerPool;

struct PolicyOptions {
  // Plain-loop reference kernels instead of the fast ones (for verification;
  // the int8 reference kernels allocate their scratch).
  bool reference_kernels = false;
  // Threads that run one step (the caller's plus threads - 1 workers created
  // at load). Outputs are bitwise identical for every thread count.
  int threads = 1;
  // Optional caller-owned arena: 64-byte aligned, at least RequiredArenaBytes.
  void* arena = nullptr;
  size_t arena_bytes = 0;
  // mlock() the weights, the arena and the LSTM state at load, so no step
  // waits on a page fault; fails (naming RLIMIT_MEMLOCK) when the limit is
  // too small.
  bool lock_memory = false;
  // >= 0: worker thread i (1 .. threads - 1) runs only on CPU
  // (pin_first_cpu + i) % CPUs. The calling thread is the caller's to pin.
  int pin_first_cpu = -1;
};

constexpr int kMaxStages = 16;

// Wall time per stage of one Step(), indexed like Policy::stage_names().
struct StageTimes {
  std::array<double, kMaxStages> seconds{};
};

class Policy {
 public:
  static Status Load(const std::string& path, const PolicyOptions& options,
                     std::unique_ptr<Policy>* out);
  ~Policy();

  // Runs one tick. On error (wrong frame size, NaN/Inf input, non-finite
  // output) the message names the input, `out` is not written, and for input
  // errors the LSTM state and tick counter are left untouched.
  Status Step(const Observation& obs, PolicyOutput* out, StageTimes* times = nullptr);

  // Zeros the LSTM state and the tick counter (start of an episode).
  void Reset();

  const ModelConfig& config() const { return config_; }
  int CameraIndex(std::string_view name) const;  // -1 when absent
  int LowDimIndex(std::string_view name) const;  // -1 when absent
  int64_t tick() const { return tick_; }
  size_t arena_bytes() const { return arena_bytes_; }
  size_t weight_bytes() const;
  const std::vector<std::string>& stage_names() const;

  // GMM heads: the last step's K component means (K x action_dim, after tanh)
  // and logits; nullptr for deterministic heads. Valid until the next Step.
  const float* gmm_means() const { return gmm_means_; }
  const float* gmm_logits() const { return gmm_logits_; }

  // Arena size a blob's policy needs (to pass a caller-owned arena).
  static Status RequiredArenaBytes(const std::string& path, size_t* bytes);

 private:
  Policy();
  Status Init(const PolicyOptions& options);
  Status LockMemory() const;
  Status CheckObservation(const Observation& obs) const;
  void RunLinear(const Op& op, const float* x, float* y);
  float* Resolve(int buffer, int offset) const;

  std::unique_ptr<Blob> blob_;
  ModelConfig config_;
  std::unique_ptr<Program> program_;
  std::unique_ptr<WorkerPool> pool_;
  bool reference_ = false;
  std::vector<size_t> offsets_;
  uint8_t* arena_ = nullptr;
  std::unique_ptr<uint8_t[]> owned_arena_;
  size_t arena_bytes_ = 0;
  std::vector<float> h_, c_;  // LSTM state, layers x hidden
  int64_t tick_ = 0;
  const Observation* obs_ = nullptr;  // during Step
  const float* gmm_means_ = nullptr;
  const float* gmm_logits_ = nullptr;
};

}  // namespace hydra
