// Policy: a HYDRA policy loaded from a blob, stepped once per control tick.
//
//   std::unique_ptr<hydra::Policy> policy;
//   hydra::Status s = hydra::Policy::Load("model.hblob", {}, &policy);
//   hydra::InputMap in;                       // inputs by config name
//   in.SetImage("agentview_image", frame);    // see policy->inputs()
//   in.SetLowDim("robot0_eef_pos", pos, 3);
//   hydra::PolicyOutput out;
//   s = policy->Step(in, &out);
//
// Load() maps the blob, validates it (see blob.h), checks every tensor
// against the config, picks the kernels for this CPU (capped by the
// environment variable HYDRA_CPU; an unknown level is an error naming the
// accepted ones), packs the weights for them, plans one arena for all
// activations and starts the worker threads; it reports the arena, threads
// and kernels through hydra/log.h. Step() allocates no heap
// memory, takes no lock and creates no thread. The LSTM state lives in the
// Policy and is reset to zeros when tick() % config().reset_every == 0, as in
// training.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hydra/export.h"
#include "hydra/model_config.h"
#include "hydra/observation.h"
#include "hydra/policy_output.h"
#include "hydra/status.h"

namespace hydra {

// The most threads one step runs on (PolicyOptions::threads is in [1, kMaxThreads]).
constexpr int kMaxThreads = 64;

struct PolicyOptions {
  // Plain-loop reference kernels instead of the fast ones (for verification;
  // the int8 reference kernels allocate their scratch).
  bool reference_kernels = false;
  // Threads that run one step (the caller's plus threads - 1 workers created
  // at load), 1 .. kMaxThreads. Outputs are bitwise identical for every
  // thread count.
  int threads = 1;
  // Optional caller-owned arena: 64-byte aligned, at least
  // RequiredArenaBytes(path, these options).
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

// The most stages (Policy::stage_names()) a policy's step has; Load() refuses
// a blob whose program would have more.
constexpr int kMaxStages = 16;

// Wall time per stage of one Step(), indexed like Policy::stage_names().
struct StageTimes {
  std::array<double, kMaxStages> seconds{};
};

// One input a policy reads, named as in its config.
struct InputSpec {
  enum class Kind { kImage, kLowDim };
  Kind kind = Kind::kLowDim;
  std::string name;
  // Image: {height, width, 3} (uint8 frame at native size); low-dim: {dim}.
  std::vector<int> shape;
  // Images: what a PixelEncoding::kConfigured frame is ("rgb8" or "bgr8", the
  // config's frame_channels; ImageView::encoding may name another) and the
  // center crop the network sees. Empty and 0 for low-dim inputs.
  std::string encoding;
  int crop_height = 0, crop_width = 0;
};

// One output of a step as a flat float array, named and shaped as `hydra-rt
// run` writes it per tick (its npz adds a leading T): action [A], mode_logits
// [2] (mode heads), waypoint [7 | 8] (sparse heads: position, quat xyzw, and
// the gripper when the head has one), gmm_means [K, A] and gmm_logits [K]
// (GMM heads).
struct OutputArray {
  std::string name;
  std::vector<int> shape;
  std::vector<float> values;
};

// The recurrent state of a policy: LSTM h and c (layers x hidden each) and
// the tick counter. Policy::SaveState then RestoreState undoes the steps in
// between (LiveLoop does when it drops a tick). Saving into the same
// PolicyState again allocates nothing.
struct PolicyState {
  std::vector<float> h, c;
  int64_t tick = 0;
};

// Inputs by config name, so a caller need not order them by hand. Build it
// once and update the views every tick: setting a name already present
// replaces its view without allocating.
class HYDRA_API InputMap {
 public:
  void SetImage(std::string_view name, const ImageView& image);
  void SetLowDim(std::string_view name, const float* data, int size);
  void Clear();

  struct ImageEntry {
    std::string name;
    ImageView view;
  };
  struct LowDimEntry {
    std::string name;
    const float* data = nullptr;
    int size = 0;
  };
  const std::vector<ImageEntry>& images() const { return images_; }
  const std::vector<LowDimEntry>& low_dim() const { return low_dim_; }

 private:
  std::vector<ImageEntry> images_;
  std::vector<LowDimEntry> low_dim_;
};

class HYDRA_API Policy {
 public:
  static Status Load(const std::string& path, const PolicyOptions& options,
                     std::unique_ptr<Policy>* out);
  // The same from a blob in memory (copied; the copy is 64-byte aligned).
  static Status LoadFromMemory(const void* data, size_t bytes, const PolicyOptions& options,
                               std::unique_ptr<Policy>* out);
  ~Policy();
  Policy(const Policy&) = delete;
  Policy& operator=(const Policy&) = delete;

  // Runs one tick. On error (wrong frame size, NaN/Inf input, non-finite
  // output) the message names the input, `out` is not written, and for input
  // errors the LSTM state and tick counter are left untouched.
  Status Step(const Observation& obs, PolicyOutput* out, StageTimes* times = nullptr);
  // The same with inputs by name: every input in inputs() must be present;
  // an unknown name is an error naming it.
  Status Step(const InputMap& inputs, PolicyOutput* out, StageTimes* times = nullptr);
  // Fills `obs` from named inputs (what Step(InputMap) does first).
  Status Bind(const InputMap& inputs, Observation* obs) const;

  // Zeros the LSTM state and the tick counter (start of an episode).
  void Reset();
  void SaveState(PolicyState* state) const;
  // kInvalidArgument (state untouched) unless `state` has this policy's sizes.
  Status RestoreState(const PolicyState& state);

  const ModelConfig& config() const;
  // Cameras first (config order), then low-dim inputs (config order).
  const std::vector<InputSpec>& inputs() const;
  int CameraIndex(std::string_view name) const;  // -1 when absent
  int LowDimIndex(std::string_view name) const;  // -1 when absent
  // The input `name` (of `kind`, if given), else kNotFound naming the inputs.
  Status FindInput(std::string_view name, const InputSpec** spec,
                   std::optional<InputSpec::Kind> kind = std::nullopt) const;
  int64_t tick() const;
  size_t arena_bytes() const;
  // Bytes of weights a step reads: packed at load plus read from the blob.
  size_t weight_bytes() const;
  const std::vector<std::string>& stage_names() const;
  // The blob as one JSON object: {"blob_version": n, "bytes": n, "checksum":
  // "crc32:8 hex digits", "config": the model config, "metadata": the blob's
  // metadata document (the exporter's accuracy table) or null}.
  const std::string& metadata() const;
  // The CPU level the fast kernels run at (e.g. "avx512vnni"), and what runs
  // each op of a step, in order, e.g. {"encoder:agentview",
  // "conv f32 winograd (avx512)"}.
  const char* cpu_level() const;
  struct OpKernel {
    std::string stage, kernel;
  };
  const std::vector<OpKernel>& kernels() const;
  // Wall time Load() took, in milliseconds.
  double load_ms() const;

  // The outputs this policy has, in the order of OutputArray, holding `out`
  // (this policy's last Step; nullptr: zeros) and the last GMM components.
  std::vector<OutputArray> OutputArrays(const PolicyOutput* out = nullptr) const;

  // GMM heads: the last step's K component means (K x action_dim, after tanh)
  // and logits; nullptr for deterministic heads. Valid until the next Step.
  const float* gmm_means() const;
  const float* gmm_logits() const;

  // Arena size a blob's policy needs with these options (their arena
  // ignored): the size depends on the threads and the kernels.
  static Status RequiredArenaBytes(const std::string& path, const PolicyOptions& options,
                                   size_t* bytes);

 private:
  class Impl;
  explicit Policy(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hydra
