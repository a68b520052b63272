#include "hydra/policy.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>

#include "arena/arena.h"
#include "hydra/blob.h"
#include "hydra/log.h"
#include "kernels/kernel_table.h"
#include "net/op_evaluators.h"
#include "net/program.h"
#include "preprocess/frame_preprocess.h"
#include "util/status_macros.h"
#include "util/worker_pool.h"

namespace hydra {
namespace {

constexpr size_t kAlign = 64;

std::vector<BufferLifetime> Lifetimes(const Program& p) {
  std::vector<BufferLifetime> life(p.buffer_floats.size());
  std::vector<bool> seen(life.size(), false);
  for (size_t b = 0; b < life.size(); ++b) life[b].bytes = p.buffer_floats[b] * sizeof(float);
  auto touch = [&](const Slot& s, int i) {
    if (s.buffer < 0) return;
    BufferLifetime& l = life[s.buffer];
    if (!seen[s.buffer]) l.first = l.last = i;
    seen[s.buffer] = true;
    l.first = std::min(l.first, i);
    l.last = std::max(l.last, i);
  };
  for (size_t i = 0; i < p.ops.size(); ++i)
    ForEachSlot(p.ops[i], [&](const Slot& s) { touch(s, static_cast<int>(i)); });
  // Outputs are read after the last op.
  const int end = static_cast<int>(p.ops.size());
  for (const Slot* s : {&p.action, &p.mode_logits, &p.waypoint, &p.gmm_means, &p.gmm_logits})
    touch(*s, end);
  return life;
}

// `bytes` of 64-byte aligned memory, owned by `owner`.
uint8_t* AlignedBytes(size_t bytes, std::unique_ptr<uint8_t[]>* owner) {
  owner->reset(new uint8_t[bytes + kAlign]);
  const uintptr_t base = reinterpret_cast<uintptr_t>(owner->get());
  return owner->get() + (kAlign - base % kAlign) % kAlign;
}

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

Status NonFinite(const char* what, int i) {
  return Status(StatusCode::kFailedPrecondition, std::string("policy output ") + what + "[" +
                                                     std::to_string(i) +
                                                     "] is not finite; no command should be sent");
}

std::vector<InputSpec> Specs(const ModelConfig& c) {
  std::vector<InputSpec> specs;
  for (const CameraConfig& cam : c.cameras)
    specs.push_back({InputSpec::Kind::kImage,
                     cam.name,
                     {cam.height, cam.width, 3},
                     cam.frame_bgr ? "bgr8" : "rgb8",
                     cam.crop_height,
                     cam.crop_width});
  for (const LowDimConfig& d : c.low_dim)
    specs.push_back({InputSpec::Kind::kLowDim, d.name, {d.dim}, "", 0, 0});
  return specs;
}

std::string MetadataJson(const Blob& blob) {
  char checksum[16];
  std::snprintf(checksum, sizeof checksum, "%08x", blob.checksum());
  const std::string_view meta = blob.metadata_json();
  return "{\"blob_version\": " + std::to_string(blob.version()) +
         ", \"bytes\": " + std::to_string(blob.size()) + ", \"checksum\": \"crc32:" + checksum +
         "\", \"config\": " + std::string(blob.config_json()) +
         ", \"metadata\": " + (meta.empty() ? std::string("null") : std::string(meta)) + "}";
}

}  // namespace

class Policy::Impl {
 public:
  Status Init(std::unique_ptr<Blob> blob, const PolicyOptions& options);
  Status Step(const Observation& obs, PolicyOutput* out, StageTimes* times);
  Status Bind(const InputMap& inputs, Observation* obs) const;
  void Reset();
  Status CheckObservation(const Observation& obs) const;
  Status LockMemory() const;
  int CameraIndex(std::string_view name) const;
  int LowDimIndex(std::string_view name) const;
  Status FindInput(std::string_view name, const InputSpec** spec,
                   std::optional<InputSpec::Kind> kind) const;

  std::unique_ptr<uint8_t[]> blob_copy_;  // LoadFromMemory's aligned copy
  std::unique_ptr<Blob> blob_;
  ModelConfig config_;
  std::vector<InputSpec> inputs_;
  Program program_;
  std::vector<Evaluator> evaluators_;  // one per op
  CpuLevel cpu_level_ = CpuLevel::kBaseline;
  std::vector<Policy::OpKernel> kernels_;  // what runs each op
  double load_ms_ = 0;
  std::unique_ptr<WorkerPool> pool_;
  std::vector<size_t> offsets_;
  uint8_t* arena_ = nullptr;
  std::unique_ptr<uint8_t[]> owned_arena_;
  size_t arena_bytes_ = 0;
  std::vector<float> h_, c_;  // LSTM state, layers x hidden
  int64_t tick_ = 0;
  StepContext ctx_;
  const float* gmm_means_ = nullptr;
  const float* gmm_logits_ = nullptr;
  std::string metadata_;  // Policy::metadata()
  int workers_ = 1;
  bool reference_ = false;

  void LogLoad(const std::string& what) const;
};

// One line for the load, then one per op: its stage and kernel.
void Policy::Impl::LogLoad(const std::string& what) const {
  char ms[32];
  std::snprintf(ms, sizeof ms, "%.1f ms", load_ms_);
  LogMessage(LogLevel::kInfo,
             what + " in " + ms + ": blob version " + std::to_string(blob_->version()) +
                 ", weights " + std::to_string(program_.weight_bytes) + " bytes, arena " +
                 std::to_string(arena_bytes_) + " bytes, " + std::to_string(workers_) +
                 " thread(s), " +
                 (reference_ ? std::string("reference kernels")
                             : std::string("fast kernels, CPU level ") + CpuLevelName(cpu_level_)));
  for (size_t i = 0; i < kernels_.size(); ++i)
    LogMessage(LogLevel::kInfo,
               "  op " + std::to_string(i) + " " + kernels_[i].stage + ": " + kernels_[i].kernel);
}

Status Policy::Impl::Init(std::unique_ptr<Blob> blob, const PolicyOptions& options) {
  blob_ = std::move(blob);
  HYDRA_RETURN_IF_ERROR(ModelConfig::FromJson(blob_->config_json(), &config_));
  inputs_ = Specs(config_);
  if (options.threads < 1 || options.threads > kMaxThreads)
    return Status(StatusCode::kInvalidArgument, "threads must be in [1, " +
                                                    std::to_string(kMaxThreads) + "], got " +
                                                    std::to_string(options.threads));
  HYDRA_RETURN_IF_ERROR(ResolveCpuLevel(std::getenv("HYDRA_CPU"), &cpu_level_));
  const KernelTable& kernels = KernelsFor(cpu_level_);
  const bool reference = options.reference_kernels;
  const int workers = reference ? 1 : options.threads;  // the reference kernels run on one
  reference_ = reference;
  workers_ = workers;
  metadata_ = MetadataJson(*blob_);
  ProgramOptions program_options;
  program_options.workers = workers;
  program_options.fast_kernels = !reference;
  program_options.kernels = &kernels;
  HYDRA_RETURN_IF_ERROR(BuildProgram(config_, *blob_, program_options, &program_));
  for (const Op& op : program_.ops) {
    evaluators_.push_back(ChooseEvaluator(op, reference));
    kernels_.push_back({program_.stage_names[op.stage], KernelDescription(op, reference, kernels)});
  }
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  if (options.pin_first_cpu >= cpus)
    return Status(StatusCode::kInvalidArgument,
                  "pin_first_cpu " + std::to_string(options.pin_first_cpu) + ": this machine has " +
                      std::to_string(cpus) + " CPUs");
  pool_ = std::make_unique<WorkerPool>(workers, options.pin_first_cpu);
  const std::vector<BufferLifetime> life = Lifetimes(program_);
  const ArenaPlan plan = PlanArena(life, kAlign);
  HYDRA_RETURN_IF_ERROR(VerifyArenaPlan(life, plan, kAlign));
  offsets_ = plan.offsets;
  arena_bytes_ = plan.total_bytes;
  if (options.arena != nullptr) {
    if (reinterpret_cast<uintptr_t>(options.arena) % kAlign != 0)
      return Status(StatusCode::kInvalidArgument, "caller arena is not 64-byte aligned");
    if (options.arena_bytes < arena_bytes_)
      return Status(StatusCode::kInvalidArgument,
                    "caller arena has " + std::to_string(options.arena_bytes) +
                        " bytes; this policy needs " + std::to_string(arena_bytes_));
    arena_ = static_cast<uint8_t*>(options.arena);
  } else {
    arena_ = AlignedBytes(arena_bytes_, &owned_arena_);
  }
  std::memset(arena_, 0, arena_bytes_);
  h_.assign(static_cast<size_t>(config_.lstm_layers) * config_.lstm_hidden, 0.f);
  c_.assign(h_.size(), 0.f);
  ctx_.config = &config_;
  ctx_.pool = pool_.get();
  ctx_.kernels = &kernels;
  ctx_.arena = arena_;
  ctx_.offsets = offsets_.data();
  ctx_.h = h_.data();
  ctx_.c = c_.data();
  if (config_.gmm) {
    gmm_means_ = ctx_.Floats(program_.gmm_means);
    gmm_logits_ = ctx_.Floats(program_.gmm_logits);
  }
  return options.lock_memory ? LockMemory() : Status::Ok();
}

Status Policy::Impl::LockMemory() const {
  auto lock = [](const void* p, size_t bytes, const std::string& what) {
    if (bytes == 0 || mlock(p, bytes) == 0) return Status::Ok();
    return Status(StatusCode::kIoError,
                  "lock_memory: mlock of " + what + " (" + std::to_string(bytes) + " bytes): " +
                      std::strerror(errno) + "; raise RLIMIT_MEMLOCK (ulimit -l) or do not lock");
  };
  for (const TensorView* t : program_.in_place)
    HYDRA_RETURN_IF_ERROR(lock(t->data, t->bytes, "tensor '" + t->name + "'"));
  for (const TensorView& t : blob_->tensors())
    HYDRA_RETURN_IF_ERROR(
        lock(t.scales, sizeof(float) * t.scale_count, "the scales of '" + t.name + "'"));
  for (const std::vector<uint8_t>& w : program_.legacy)
    HYDRA_RETURN_IF_ERROR(lock(w.data(), w.size(), "format 1/2 weights made canonical"));
  HYDRA_RETURN_IF_ERROR(
      lock(program_.packed.data(), program_.packed.bytes(), "the packed weights"));
  HYDRA_RETURN_IF_ERROR(lock(arena_, arena_bytes_, "the arena"));
  HYDRA_RETURN_IF_ERROR(lock(h_.data(), sizeof(float) * h_.size(), "the LSTM h state"));
  return lock(c_.data(), sizeof(float) * c_.size(), "the LSTM c state");
}

int Policy::Impl::CameraIndex(std::string_view name) const {
  for (size_t i = 0; i < config_.cameras.size(); ++i)
    if (config_.cameras[i].name == name) return static_cast<int>(i);
  return -1;
}

int Policy::Impl::LowDimIndex(std::string_view name) const {
  for (size_t i = 0; i < config_.low_dim.size(); ++i)
    if (config_.low_dim[i].name == name) return static_cast<int>(i);
  return -1;
}

Status Policy::Impl::FindInput(std::string_view name, const InputSpec** spec,
                               std::optional<InputSpec::Kind> kind) const {
  for (const InputSpec& input : inputs_) {
    if (input.name == name && (!kind || input.kind == *kind)) {
      *spec = &input;
      return Status::Ok();
    }
  }
  std::string names;
  for (const InputSpec& input : inputs_) names += (names.empty() ? "" : ", ") + input.name;
  const char* what = !kind ? "" : *kind == InputSpec::Kind::kImage ? "image " : "low-dim ";
  return Status(StatusCode::kNotFound, std::string("no ") + what + "input '" + std::string(name) +
                                           "'; the policy reads: " + names);
}

void Policy::Impl::Reset() {
  std::fill(h_.begin(), h_.end(), 0.f);
  std::fill(c_.begin(), c_.end(), 0.f);
  tick_ = 0;
}

Status Policy::Impl::CheckObservation(const Observation& obs) const {
  for (size_t i = 0; i < config_.cameras.size(); ++i)
    HYDRA_RETURN_IF_ERROR(CheckFrame(config_.cameras[i], obs.images[i]));
  for (size_t i = 0; i < config_.low_dim.size(); ++i) {
    const LowDimConfig& d = config_.low_dim[i];
    if (obs.low_dim[i] == nullptr || obs.low_dim_size[i] != d.dim)
      return Status(StatusCode::kInvalidArgument,
                    "low-dim input '" + d.name + "': got " +
                        (obs.low_dim[i] ? std::to_string(obs.low_dim_size[i]) : "no") +
                        " values, the policy expects " + std::to_string(d.dim));
    for (int j = 0; j < d.dim; ++j)
      if (!std::isfinite(obs.low_dim[i][j]))
        return Status(StatusCode::kInvalidArgument,
                      "low-dim input '" + d.name + "'[" + std::to_string(j) + "] is " +
                          (std::isnan(obs.low_dim[i][j]) ? "NaN" : "Inf"));
  }
  return Status::Ok();
}

Status Policy::Impl::Bind(const InputMap& inputs, Observation* obs) const {
  Observation o;
  std::array<bool, kMaxCameras> image_set{};
  std::array<bool, kMaxLowDim> low_dim_set{};
  for (const InputMap::ImageEntry& e : inputs.images()) {
    const InputSpec* spec = nullptr;
    HYDRA_RETURN_IF_ERROR(FindInput(e.name, &spec, InputSpec::Kind::kImage));
    const size_t i = static_cast<size_t>(spec - inputs_.data());  // cameras come first
    o.images[i] = e.view;
    image_set[i] = true;
  }
  for (const InputMap::LowDimEntry& e : inputs.low_dim()) {
    const InputSpec* spec = nullptr;
    HYDRA_RETURN_IF_ERROR(FindInput(e.name, &spec, InputSpec::Kind::kLowDim));
    const size_t i = static_cast<size_t>(spec - inputs_.data()) - config_.cameras.size();
    o.low_dim[i] = e.data;
    o.low_dim_size[i] = e.size;
    low_dim_set[i] = true;
  }
  for (size_t i = 0; i < config_.cameras.size(); ++i)
    if (!image_set[i])
      return Status(StatusCode::kInvalidArgument,
                    "input '" + config_.cameras[i].name + "' (camera) is missing");
  for (size_t i = 0; i < config_.low_dim.size(); ++i)
    if (!low_dim_set[i])
      return Status(StatusCode::kInvalidArgument,
                    "input '" + config_.low_dim[i].name + "' (low-dim) is missing");
  *obs = o;
  return Status::Ok();
}

Status Policy::Impl::Step(const Observation& obs, PolicyOutput* out, StageTimes* times) {
  HYDRA_RETURN_IF_ERROR(CheckObservation(obs));
  if (tick_ % config_.reset_every == 0) {
    std::fill(h_.begin(), h_.end(), 0.f);
    std::fill(c_.begin(), c_.end(), 0.f);
  }
  ctx_.obs = &obs;
  using Clock = std::chrono::steady_clock;
  Clock::time_point stage_start = Clock::now();
  int stage = program_.ops.empty() ? 0 : program_.ops[0].stage;
  for (size_t i = 0; i < program_.ops.size(); ++i) {
    const Op& op = program_.ops[i];
    if (times != nullptr && op.stage != stage) {
      const Clock::time_point now = Clock::now();
      times->seconds[stage] += std::chrono::duration<double>(now - stage_start).count();
      stage_start = now;
      stage = op.stage;
    }
    evaluators_[i](op, ctx_);
  }
  if (times != nullptr)
    times->seconds[stage] += std::chrono::duration<double>(Clock::now() - stage_start).count();
  ctx_.obs = nullptr;
  ++tick_;

  PolicyOutput o;
  const float* action = ctx_.Floats(program_.action);
  o.action_dim = config_.action_dim;
  for (int i = 0; i < o.action_dim; ++i) {
    if (!std::isfinite(action[i])) return NonFinite("action", i);
    o.action[i] = action[i];
  }
  if (config_.has_mode_head) {
    const float* m = ctx_.Floats(program_.mode_logits);
    for (int i = 0; i < 2; ++i) {
      if (!std::isfinite(m[i])) return NonFinite("mode_logits", i);
      o.mode_logits[i] = m[i];
    }
    o.has_mode = true;
  }
  if (config_.has_sparse_head) {
    const float* w = ctx_.Floats(program_.waypoint);
    for (int i = 0; i < config_.waypoint_dim(); ++i)
      if (!std::isfinite(w[i])) return NonFinite("waypoint", i);
    std::copy(w, w + 3, o.waypoint_position.begin());
    std::copy(w + 3, w + 7, o.waypoint_quat_xyzw.begin());
    o.has_waypoint = true;
    o.has_waypoint_gripper = config_.waypoint_gripper;
    if (config_.waypoint_gripper) o.waypoint_gripper = w[7];
  }
  *out = o;
  return Status::Ok();
}

// ---- InputMap ----

void InputMap::SetImage(std::string_view name, const ImageView& image) {
  for (ImageEntry& e : images_)
    if (e.name == name) {
      e.view = image;
      return;
    }
  images_.push_back({std::string(name), image});
}

void InputMap::SetLowDim(std::string_view name, const float* data, int size) {
  for (LowDimEntry& e : low_dim_)
    if (e.name == name) {
      e.data = data;
      e.size = size;
      return;
    }
  low_dim_.push_back({std::string(name), data, size});
}

void InputMap::Clear() {
  images_.clear();
  low_dim_.clear();
}

// ---- Policy: forwards to Impl ----

Policy::Policy(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Policy::~Policy() = default;

Status Policy::Load(const std::string& path, const PolicyOptions& options,
                    std::unique_ptr<Policy>* out) {
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<Blob> blob;
  HYDRA_RETURN_IF_ERROR(Blob::Open(path, &blob));
  auto impl = std::make_unique<Impl>();
  const Status s = impl->Init(std::move(blob), options);
  if (!s.ok()) return Status(s.code(), path + ": " + s.message());
  impl->load_ms_ = MillisecondsSince(start);
  impl->LogLoad("loaded " + path);
  out->reset(new Policy(std::move(impl)));
  return Status::Ok();
}

Status Policy::LoadFromMemory(const void* data, size_t bytes, const PolicyOptions& options,
                              std::unique_ptr<Policy>* out) {
  if (data == nullptr && bytes > 0)
    return Status(StatusCode::kInvalidArgument, "blob in memory: null data");
  const auto start = std::chrono::steady_clock::now();
  auto impl = std::make_unique<Impl>();
  uint8_t* aligned = AlignedBytes(bytes, &impl->blob_copy_);
  if (bytes > 0) std::memcpy(aligned, data, bytes);
  std::unique_ptr<Blob> blob;
  Status s = Blob::FromMemory(aligned, bytes, &blob);
  if (s.ok()) s = impl->Init(std::move(blob), options);
  if (!s.ok()) return Status(s.code(), "blob in memory: " + s.message());
  impl->load_ms_ = MillisecondsSince(start);
  impl->LogLoad("loaded a blob from memory");
  out->reset(new Policy(std::move(impl)));
  return Status::Ok();
}

Status Policy::RequiredArenaBytes(const std::string& path, const PolicyOptions& options,
                                  size_t* bytes) {
  PolicyOptions own = options;
  own.arena = nullptr;
  own.arena_bytes = 0;
  std::unique_ptr<Policy> p;
  HYDRA_RETURN_IF_ERROR(Load(path, own, &p));
  *bytes = p->arena_bytes();
  return Status::Ok();
}

Status Policy::Step(const Observation& obs, PolicyOutput* out, StageTimes* times) {
  return impl_->Step(obs, out, times);
}

Status Policy::Step(const InputMap& inputs, PolicyOutput* out, StageTimes* times) {
  Observation obs;
  HYDRA_RETURN_IF_ERROR(impl_->Bind(inputs, &obs));
  return impl_->Step(obs, out, times);
}

Status Policy::Bind(const InputMap& inputs, Observation* obs) const {
  return impl_->Bind(inputs, obs);
}

void Policy::Reset() { impl_->Reset(); }

void Policy::SaveState(PolicyState* state) const {
  state->h.assign(impl_->h_.begin(), impl_->h_.end());
  state->c.assign(impl_->c_.begin(), impl_->c_.end());
  state->tick = impl_->tick_;
}

Status Policy::RestoreState(const PolicyState& state) {
  if (state.h.size() != impl_->h_.size() || state.c.size() != impl_->c_.size())
    return Status(StatusCode::kInvalidArgument,
                  "policy state has " + std::to_string(state.h.size()) + " + " +
                      std::to_string(state.c.size()) + " values, this policy's has " +
                      std::to_string(impl_->h_.size()) + " + " + std::to_string(impl_->c_.size()));
  std::copy(state.h.begin(), state.h.end(), impl_->h_.begin());
  std::copy(state.c.begin(), state.c.end(), impl_->c_.begin());
  impl_->tick_ = state.tick;
  return Status::Ok();
}
const ModelConfig& Policy::config() const { return impl_->config_; }
const std::vector<InputSpec>& Policy::inputs() const { return impl_->inputs_; }
std::vector<OutputArray> Policy::OutputArrays(const PolicyOutput* out) const {
  const ModelConfig& c = config();
  const PolicyOutput none;
  const PolicyOutput& o = out != nullptr ? *out : none;
  std::vector<OutputArray> arrays;
  arrays.push_back({"action", {c.action_dim}, {o.action.begin(), o.action.begin() + c.action_dim}});
  if (c.has_mode_head)
    arrays.push_back({"mode_logits", {2}, {o.mode_logits.begin(), o.mode_logits.end()}});
  if (c.has_sparse_head) {
    OutputArray w{"waypoint", {c.waypoint_dim()}, {}};
    w.values.assign(o.waypoint_position.begin(), o.waypoint_position.end());
    w.values.insert(w.values.end(), o.waypoint_quat_xyzw.begin(), o.waypoint_quat_xyzw.end());
    if (c.waypoint_dim() == 8) w.values.push_back(o.waypoint_gripper);
    arrays.push_back(std::move(w));
  }
  if (c.gmm) {
    const size_t k = static_cast<size_t>(c.gmm_modes), a = static_cast<size_t>(c.action_dim);
    const float* means = out != nullptr ? gmm_means() : nullptr;
    const float* logits = out != nullptr ? gmm_logits() : nullptr;
    arrays.push_back(
        {"gmm_means",
         {c.gmm_modes, c.action_dim},
         means ? std::vector<float>(means, means + k * a) : std::vector<float>(k * a)});
    arrays.push_back({"gmm_logits",
                      {c.gmm_modes},
                      logits ? std::vector<float>(logits, logits + k) : std::vector<float>(k)});
  }
  return arrays;
}

int Policy::CameraIndex(std::string_view name) const { return impl_->CameraIndex(name); }
int Policy::LowDimIndex(std::string_view name) const { return impl_->LowDimIndex(name); }
Status Policy::FindInput(std::string_view name, const InputSpec** spec,
                         std::optional<InputSpec::Kind> kind) const {
  return impl_->FindInput(name, spec, kind);
}
int64_t Policy::tick() const { return impl_->tick_; }
size_t Policy::arena_bytes() const { return impl_->arena_bytes_; }
size_t Policy::weight_bytes() const { return impl_->program_.weight_bytes; }
const std::vector<std::string>& Policy::stage_names() const { return impl_->program_.stage_names; }
const std::string& Policy::metadata() const { return impl_->metadata_; }
const char* Policy::cpu_level() const { return CpuLevelName(impl_->cpu_level_); }
const std::vector<Policy::OpKernel>& Policy::kernels() const { return impl_->kernels_; }
double Policy::load_ms() const { return impl_->load_ms_; }
const float* Policy::gmm_means() const { return impl_->gmm_means_; }
const float* Policy::gmm_logits() const { return impl_->gmm_logits_; }

}  // namespace hydra
