#include "hydra/policy.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "hydra/arena.h"
#include "kernels/kernels.h"
#include "net/parallel_ops.h"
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
  for (size_t i = 0; i < p.ops.size(); ++i) {
    const Op& op = p.ops[i];
    for (const Slot* s :
         {&op.in, &op.residual, &op.out, &op.scratch, &op.scratch2, &op.quant_scratch})
      touch(*s, static_cast<int>(i));
  }
  // Outputs are read after the last op.
  const int end = static_cast<int>(p.ops.size());
  for (const Slot* s : {&p.action, &p.mode_logits, &p.waypoint, &p.gmm_means, &p.gmm_logits})
    touch(*s, end);
  return life;
}

void Activate(Activation act, int n, float* y) {
  if (act == Activation::kRelu) ref::Relu(n, y);
  if (act == Activation::kTanh) ref::Tanh(n, y);
}

Status NonFinite(const char* what, int i) {
  return Status(StatusCode::kFailedPrecondition, std::string("policy output ") + what + "[" +
                                                     std::to_string(i) +
                                                     "] is not finite; no command should be sent");
}

}  // namespace

Policy::Policy() = default;
Policy::~Policy() = default;

Status Policy::Load(const std::string& path, const PolicyOptions& options,
                    std::unique_ptr<Policy>* out) {
  std::unique_ptr<Policy> p(new Policy());
  HYDRA_RETURN_IF_ERROR(Blob::Open(path, &p->blob_));
  Status s = ModelConfig::FromJson(p->blob_->config_json(), &p->config_);
  if (!s.ok()) return Status(s.code(), path + ": " + s.message());
  s = p->Init(options);
  if (!s.ok()) return Status(s.code(), path + ": " + s.message());
  *out = std::move(p);
  return Status::Ok();
}

Status Policy::RequiredArenaBytes(const std::string& path, size_t* bytes) {
  std::unique_ptr<Policy> p;
  HYDRA_RETURN_IF_ERROR(Load(path, PolicyOptions{}, &p));
  *bytes = p->arena_bytes();
  return Status::Ok();
}

Status Policy::Init(const PolicyOptions& options) {
  if (options.threads < 1 || options.threads > 64)
    return Status(StatusCode::kInvalidArgument,
                  "threads must be in [1, 64], got " + std::to_string(options.threads));
  reference_ = options.reference_kernels;
  const int workers = reference_ ? 1 : options.threads;
  program_ = std::make_unique<Program>();
  HYDRA_RETURN_IF_ERROR(BuildProgram(config_, *blob_, program_.get()));
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  if (options.pin_first_cpu >= cpus)
    return Status(StatusCode::kInvalidArgument,
                  "pin_first_cpu " + std::to_string(options.pin_first_cpu) + ": this machine has " +
                      std::to_string(cpus) + " CPUs");
  pool_ = std::make_unique<WorkerPool>(workers, options.pin_first_cpu);
  const std::vector<BufferLifetime> life = Lifetimes(*program_);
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
    owned_arena_.reset(new uint8_t[arena_bytes_ + kAlign]);
    const uintptr_t base = reinterpret_cast<uintptr_t>(owned_arena_.get());
    arena_ = owned_arena_.get() + (kAlign - base % kAlign) % kAlign;
  }
  std::memset(arena_, 0, arena_bytes_);
  h_.assign(static_cast<size_t>(config_.lstm_layers) * config_.lstm_hidden, 0.f);
  c_.assign(h_.size(), 0.f);
  if (config_.gmm) {
    gmm_means_ = Resolve(program_->gmm_means.buffer, 0);
    gmm_logits_ = Resolve(program_->gmm_logits.buffer, 0);
  }
  return options.lock_memory ? LockMemory() : Status::Ok();
}

Status Policy::LockMemory() const {
  auto lock = [](const void* p, size_t bytes, const std::string& what) {
    if (bytes == 0 || mlock(p, bytes) == 0) return Status::Ok();
    return Status(StatusCode::kIoError,
                  "lock_memory: mlock of " + what + " (" + std::to_string(bytes) + " bytes): " +
                      std::strerror(errno) + "; raise RLIMIT_MEMLOCK (ulimit -l) or do not lock");
  };
  for (const TensorView& t : blob_->tensors()) {
    HYDRA_RETURN_IF_ERROR(lock(t.data, t.bytes, "tensor '" + t.name + "'"));
    HYDRA_RETURN_IF_ERROR(lock(t.scales, sizeof(float) * t.scale_count, "its scales"));
  }
  HYDRA_RETURN_IF_ERROR(lock(arena_, arena_bytes_, "the arena"));
  HYDRA_RETURN_IF_ERROR(lock(h_.data(), sizeof(float) * h_.size(), "the LSTM h state"));
  return lock(c_.data(), sizeof(float) * c_.size(), "the LSTM c state");
}

size_t Policy::weight_bytes() const { return program_->weight_bytes; }
const std::vector<std::string>& Policy::stage_names() const { return program_->stage_names; }

int Policy::CameraIndex(std::string_view name) const {
  for (size_t i = 0; i < config_.cameras.size(); ++i)
    if (config_.cameras[i].name == name) return static_cast<int>(i);
  return -1;
}

int Policy::LowDimIndex(std::string_view name) const {
  for (size_t i = 0; i < config_.low_dim.size(); ++i)
    if (config_.low_dim[i].name == name) return static_cast<int>(i);
  return -1;
}

void Policy::Reset() {
  std::fill(h_.begin(), h_.end(), 0.f);
  std::fill(c_.begin(), c_.end(), 0.f);
  tick_ = 0;
}

float* Policy::Resolve(int buffer, int offset) const {
  if (buffer == Slot::kLstmH) return const_cast<float*>(h_.data()) + offset;
  return reinterpret_cast<float*>(arena_ + offsets_[buffer]) + offset;
}

Status Policy::CheckObservation(const Observation& obs) const {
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

void Policy::RunLinear(const Op& op, const float* x, float* y) {
  if (op.qweight != nullptr && reference_)
    ref::LinearInt8(op.rows, op.cols, op.qweight, op.weight_scale, op.bias, x, op.unsigned_input,
                    y);
  else if (op.qweight != nullptr)
    ParallelLinearInt8(pool_.get(), op.rows, op.cols, op.qweight, op.weight_scale, op.row_sums,
                       op.bias, x, op.unsigned_input,
                       reinterpret_cast<uint8_t*>(Resolve(op.quant_scratch.buffer, 0)), y);
  else if (op.hweight != nullptr && reference_)
    ref::LinearF16(op.rows, op.cols, op.hweight, op.bias, x, y);
  else if (op.hweight != nullptr)
    ParallelLinearF16(pool_.get(), op.rows, op.cols, op.hweight, op.bias, x, y);
  else if (reference_)
    ref::Linear(op.rows, op.cols, op.weight, op.bias, x, y);
  else
    ParallelLinear(pool_.get(), op.rows, op.cols, op.weight, op.bias, x, y);
}

Status Policy::Step(const Observation& obs, PolicyOutput* out, StageTimes* times) {
  HYDRA_RETURN_IF_ERROR(CheckObservation(obs));
  if (tick_ % config_.reset_every == 0) {
    std::fill(h_.begin(), h_.end(), 0.f);
    std::fill(c_.begin(), c_.end(), 0.f);
  }
  using Clock = std::chrono::steady_clock;
  Clock::time_point stage_start = Clock::now();
  int stage = program_->ops.empty() ? 0 : program_->ops[0].stage;
  for (const Op& op : program_->ops) {
    if (times != nullptr && op.stage != stage) {
      const Clock::time_point now = Clock::now();
      times->seconds[stage] += std::chrono::duration<double>(now - stage_start).count();
      stage_start = now;
      stage = op.stage;
    }
    float* y = op.out.valid() ? Resolve(op.out.buffer, op.out.offset) : nullptr;
    const float* x = op.in.valid() ? Resolve(op.in.buffer, op.in.offset) : nullptr;
    switch (op.kind) {
      case OpKind::kPreprocess:
        PreprocessFrame(config_.cameras[op.index], config_.image_scale, obs.images[op.index],
                        Resolve(op.scratch.buffer, 0), y);
        break;
      case OpKind::kConv: {
        ConvEpilogue e;
        e.bias = op.bias;
        e.relu = op.act == Activation::kRelu;
        e.residual =
            op.residual.valid() ? Resolve(op.residual.buffer, op.residual.offset) : nullptr;
        if (op.qweight != nullptr && reference_)
          ref::Conv2dInt8(op.conv, x, op.qweight, op.weight_scale, e, y);
        else if (op.qweight != nullptr)
          ParallelConvInt8(pool_.get(), op.conv, x, op.qweight, op.weight_scale, e,
                           reinterpret_cast<uint8_t*>(Resolve(op.scratch.buffer, 0)), y);
        else if (reference_)
          ref::Conv2d(op.conv, x, op.weight, e, y);
        else
          ParallelConv(pool_.get(), op.conv, x, op.weight, e, y);
        break;
      }
      case OpKind::kMaxPool:
        if (reference_)
          ref::MaxPool2d(op.index, op.height, op.width, op.channels, 3, 2, 1, x, y);
        else
          ParallelMaxPool3x3s2(pool_.get(), op.index, op.height, op.width, op.channels, x, y);
        break;
      case OpKind::kSpatialSoftmax:
        if (reference_)
          ref::SpatialSoftmax(op.channels, op.height, op.width, op.rows,
                              config_.keypoint_temperature, x, op.weight, op.bias, y);
        else
          fast::SpatialSoftmax(op.channels, op.height, op.width, op.rows,
                               config_.keypoint_temperature, x, op.weight, op.bias,
                               Resolve(op.scratch.buffer, 0), y);
        break;
      case OpKind::kLowDim:
        std::memcpy(y, obs.low_dim[op.index], sizeof(float) * op.rows);
        break;
      case OpKind::kLstm: {
        const int hidden = config_.lstm_hidden;
        const int in_dim = op.cols - hidden;
        float* xh = Resolve(op.scratch.buffer, 0);
        float* gates = Resolve(op.scratch2.buffer, 0);
        float* h = y;
        float* c = c_.data() + static_cast<size_t>(op.index) * hidden;
        std::memcpy(xh, x, sizeof(float) * in_dim);
        std::memcpy(xh + in_dim, h, sizeof(float) * hidden);
        RunLinear(op, xh, gates);
        ref::LstmCell(hidden, gates, h, c);
        break;
      }
      case OpKind::kLinear:
        RunLinear(op, x, y);
        Activate(op.act, op.rows, y);
        break;
      case OpKind::kGmmSelect: {
        const float* logits = Resolve(op.residual.buffer, op.residual.offset);
        int best = 0;
        for (int k = 1; k < op.rows; ++k)
          if (logits[k] > logits[best]) best = k;
        std::memcpy(y, x + static_cast<size_t>(best) * op.cols, sizeof(float) * op.cols);
        break;
      }
      case OpKind::kWaypoint: {
        for (int i = 0; i < op.rows; ++i) y[i] = x[i] * op.aux[i] + op.bias[i];
        const float n = std::sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6]) + 1e-8f;
        for (int i = 3; i < 7; ++i) y[i] /= n;
        break;
      }
    }
  }
  if (times != nullptr)
    times->seconds[stage] += std::chrono::duration<double>(Clock::now() - stage_start).count();
  ++tick_;

  PolicyOutput o;
  const Program& p = *program_;
  const float* action = Resolve(p.action.buffer, 0);
  o.action_dim = config_.action_dim;
  for (int i = 0; i < o.action_dim; ++i) {
    if (!std::isfinite(action[i])) return NonFinite("action", i);
    o.action[i] = action[i];
  }
  if (config_.has_mode_head) {
    const float* m = Resolve(p.mode_logits.buffer, 0);
    for (int i = 0; i < 2; ++i) {
      if (!std::isfinite(m[i])) return NonFinite("mode_logits", i);
      o.mode_logits[i] = m[i];
    }
    o.has_mode = true;
  }
  if (config_.has_sparse_head) {
    const float* w = Resolve(p.waypoint.buffer, 0);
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

}  // namespace hydra
