#include "hydra/live_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <utility>

namespace hydra {
namespace {

constexpr int kControllerDims = 6;  // dpos xyz, drot rpy: zero in a hold

// The end-effector pose inputs a policy may name: the HYDRA authors' and robomimic's.
constexpr std::pair<const char*, const char*> kPoseInputs[] = {
    {"ee_position", "ee_orientation"}, {"robot0_eef_pos", "robot0_eef_quat"}};

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g s", s);
  return buf;
}

// One policy input's latest value.
struct Slot {
  std::string name;
  bool image = false;
  int index = 0;               // into config cameras or low_dim
  std::vector<uint8_t> bytes;  // image: rows packed
  std::vector<float> values;   // low-dim
  bool received = false;
  double stamp = 0.0;
  std::string error;  // why the last Set was refused; "" when it was accepted
};

}  // namespace

const char* HoldReasonName(HoldReason reason) {
  switch (reason) {
    case HoldReason::kNone:
      return "none";
    case HoldReason::kStale:
      return "stale";
    case HoldReason::kSkewed:
      return "skewed";
    case HoldReason::kDeadlineMissed:
      return "deadline_missed";
    case HoldReason::kInvalidInput:
      return "invalid_input";
    case HoldReason::kUnsafe:
      return "unsafe";
  }
  return "unknown";
}

Status FindPoseInputs(const ModelConfig& c, int* position, int* orientation) {
  for (const auto& [pos, quat] : kPoseInputs) {
    *position = *orientation = -1;
    for (size_t i = 0; i < c.low_dim.size(); ++i) {
      if (c.low_dim[i].name == pos && c.low_dim[i].dim == 3) *position = static_cast<int>(i);
      if (c.low_dim[i].name == quat && c.low_dim[i].dim == 4) *orientation = static_cast<int>(i);
    }
    if (*position >= 0 && *orientation >= 0) return Status::Ok();
  }
  std::string names;
  for (const auto& [pos, quat] : kPoseInputs)
    names += std::string(names.empty() ? "" : " or ") + pos + "[3] + " + quat + "[4]";
  return Status(StatusCode::kInvalidArgument, "the policy has no pose inputs (" + names + ")");
}

class LiveLoop::Impl {
 public:
  Status Init(std::unique_ptr<Policy> policy, std::unique_ptr<SegmentChecker> checker,
              const LiveLoopOptions& options);
  Status Find(std::string_view name, bool image, Slot** slot);
  Status Accept(Slot* slot, Status check, const void* data, double stamp_s);
  void Tick(LiveTick* out);
  void Hold(HoldReason reason, const std::string& detail, LiveTick* out);
  void Undo();
  void Reset();

  std::unique_ptr<Policy> policy_;
  std::unique_ptr<SegmentChecker> checker_;
  LiveLoopOptions options_;
  SteadyClock steady_;
  ControlClock* clock_ = nullptr;
  ManualClock control_time_;  // the mode machine's: tick_seconds per committed tick
  std::unique_ptr<ModeMachine> machine_, saved_machine_;
  PolicyState saved_state_;
  std::vector<Slot> slots_;
  Observation obs_;
  int position_ = -1, orientation_ = -1;
  std::array<double, kMaxActionDim> last_command_{};
  int64_t committed_ = 0;
  LiveCounters counters_;
};

Status LiveLoop::Impl::Init(std::unique_ptr<Policy> policy, std::unique_ptr<SegmentChecker> checker,
                            const LiveLoopOptions& options) {
  if (policy == nullptr) return Status(StatusCode::kInvalidArgument, "live loop: no policy");
  const std::pair<const char*, double> limits[] = {{"tick_seconds", options.tick_seconds},
                                                   {"max_age_s", options.max_age_s},
                                                   {"max_skew_s", options.max_skew_s},
                                                   {"deadline_s", options.deadline_s}};
  for (const auto& [name, value] : limits)
    if (!std::isfinite(value) || value <= 0.0)
      return Status(StatusCode::kInvalidArgument, std::string("live loop: ") + name +
                                                      " must be finite and > 0, got " +
                                                      std::to_string(value));
  const ModelConfig& c = policy->config();
  Status s = FindPoseInputs(c, &position_, &orientation_);
  if (!s.ok()) return Status(s.code(), "live loop: " + s.message());
  policy_ = std::move(policy);
  checker_ = std::move(checker);
  options_ = options;
  clock_ = options.clock != nullptr ? options.clock : &steady_;
  s = ModeMachine::Create(options.machine, &control_time_, checker_.get(), &machine_);
  if (!s.ok()) return s;
  saved_machine_ = std::make_unique<ModeMachine>(*machine_);
  policy_->SaveState(&saved_state_);  // sizes the snapshot once
  for (size_t i = 0; i < c.cameras.size(); ++i) {
    Slot slot;
    slot.name = c.cameras[i].name;
    slot.image = true;
    slot.index = static_cast<int>(i);
    slot.bytes.reserve(static_cast<size_t>(c.cameras[i].height) * c.cameras[i].width * 3);
    slots_.push_back(std::move(slot));
  }
  for (size_t i = 0; i < c.low_dim.size(); ++i) {
    Slot slot;
    slot.name = c.low_dim[i].name;
    slot.index = static_cast<int>(i);
    slot.values.reserve(static_cast<size_t>(c.low_dim[i].dim));
    slots_.push_back(std::move(slot));
  }
  return Status::Ok();
}

Status LiveLoop::Impl::Find(std::string_view name, bool image, Slot** out) {
  for (Slot& slot : slots_)
    if (slot.image == image && slot.name == name) {
      *out = &slot;
      return Status::Ok();
    }
  std::string names;
  for (const Slot& slot : slots_) names += (names.empty() ? "" : ", ") + slot.name;
  return Status(StatusCode::kNotFound, std::string("no ") + (image ? "image" : "low-dim") +
                                           " input '" + std::string(name) +
                                           "'; the policy reads: " + names);
}

// Records the outcome of `check` (the caller's validation of the data) and of
// the data and stamp checks in `slot`; on success the caller copies the data.
Status LiveLoop::Impl::Accept(Slot* slot, Status check, const void* data, double stamp_s) {
  if (check.ok() && data == nullptr) check = Status(StatusCode::kInvalidArgument, "no data");
  if (check.ok() && !std::isfinite(stamp_s))
    check =
        Status(StatusCode::kInvalidArgument, "stamp " + std::to_string(stamp_s) + " is not finite");
  if (!check.ok()) {
    slot->error = "input '" + slot->name + "': " + check.message();
    return Status(check.code(), slot->error);
  }
  slot->error.clear();
  slot->received = true;
  slot->stamp = stamp_s;
  return check;
}

void LiveLoop::Impl::Hold(HoldReason reason, const std::string& detail, LiveTick* out) {
  out->hold = reason;
  out->detail = detail;
  out->tick = -1;
  out->output = PolicyOutput{};
  out->result = TickResult{};
  Command& c = out->result.command;
  c.source = CommandSource::kHold;
  c.action_dim = policy_->config().action_dim;
  for (int i = kControllerDims; i < c.action_dim; ++i) c.action[i] = last_command_[i];
  ++counters_.by[static_cast<int>(reason)];
}

void LiveLoop::Impl::Undo() {
  static_cast<void>(policy_->RestoreState(saved_state_));  // sizes match: saved from this policy
  *machine_ = *saved_machine_;
}

void LiveLoop::Impl::Tick(LiveTick* out) {
  ++counters_.ticks;
  out->detail.clear();
  out->elapsed_s = 0.0;
  const double start = clock_->Now();
  out->start_s = start;
  if (!std::isfinite(start))
    return Hold(HoldReason::kInvalidInput, "the clock read " + std::to_string(start), out);
  const Slot* oldest = nullptr;
  const Slot* newest = nullptr;
  for (const Slot& slot : slots_) {
    if (!slot.error.empty()) return Hold(HoldReason::kInvalidInput, slot.error, out);
    if (!slot.received)
      return Hold(HoldReason::kStale, "input '" + slot.name + "': nothing received yet", out);
    const double age = start - slot.stamp;
    if (age > options_.max_age_s)
      return Hold(HoldReason::kStale,
                  "input '" + slot.name + "' is " + Seconds(age) + " old (max_age_s " +
                      Seconds(options_.max_age_s) + ")",
                  out);
    if (-age > options_.max_skew_s)
      return Hold(HoldReason::kInvalidInput,
                  "input '" + slot.name + "' is stamped " + Seconds(-age) +
                      " ahead of the clock (more than max_skew_s " + Seconds(options_.max_skew_s) +
                      ")",
                  out);
    if (oldest == nullptr || slot.stamp < oldest->stamp) oldest = &slot;
    if (newest == nullptr || slot.stamp > newest->stamp) newest = &slot;
  }
  if (newest != nullptr && newest->stamp - oldest->stamp > options_.max_skew_s)
    return Hold(HoldReason::kSkewed,
                "inputs '" + oldest->name + "' and '" + newest->name + "' are " +
                    Seconds(newest->stamp - oldest->stamp) + " apart (max_skew_s " +
                    Seconds(options_.max_skew_s) + ")",
                out);
  Pose eef;
  for (int i = 0; i < 3; ++i) eef.position[i] = obs_.low_dim[position_][i];
  for (int i = 0; i < 4; ++i) eef.quat_xyzw[i] = obs_.low_dim[orientation_][i];
  Status s = ValidatePose(eef, "end-effector pose");
  if (!s.ok()) return Hold(HoldReason::kInvalidInput, s.message(), out);

  policy_->SaveState(&saved_state_);
  *saved_machine_ = *machine_;
  s = policy_->Step(obs_, &out->output);
  if (!s.ok()) {
    Undo();
    return Hold(
        s.code() == StatusCode::kInvalidArgument ? HoldReason::kInvalidInput : HoldReason::kUnsafe,
        s.message(), out);
  }
  s = machine_->Tick(out->output, eef, &out->result);
  if (!s.ok()) {
    Undo();
    return Hold(HoldReason::kUnsafe, "mode machine: " + s.message(), out);
  }
  out->elapsed_s = clock_->Now() - start;
  if (!(out->elapsed_s <= options_.deadline_s)) {
    const double elapsed = out->elapsed_s;
    Undo();
    Hold(HoldReason::kDeadlineMissed,
         "policy step + mode machine took " + Seconds(elapsed) + " (deadline_s " +
             Seconds(options_.deadline_s) + ")",
         out);
    out->elapsed_s = elapsed;
    return;
  }
  const Command& c = out->result.command;
  std::copy(c.action.begin(), c.action.end(), last_command_.begin());
  control_time_.Advance(options_.tick_seconds);
  out->hold = HoldReason::kNone;
  out->tick = committed_++;
  ++counters_.by[static_cast<int>(HoldReason::kNone)];
}

void LiveLoop::Impl::Reset() {
  policy_->Reset();
  machine_->Reset();
  control_time_.Set(0.0);
  for (Slot& slot : slots_) {
    slot.received = false;
    slot.error.clear();
  }
  last_command_ = {};
  committed_ = 0;
  counters_ = LiveCounters{};
}

// ---- LiveLoop: forwards to Impl ----

LiveLoop::LiveLoop(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LiveLoop::~LiveLoop() = default;

Status LiveLoop::Create(std::unique_ptr<Policy> policy, std::unique_ptr<SegmentChecker> checker,
                        const LiveLoopOptions& options, std::unique_ptr<LiveLoop>* out) {
  auto impl = std::make_unique<Impl>();
  Status s = impl->Init(std::move(policy), std::move(checker), options);
  if (!s.ok()) return s;
  out->reset(new LiveLoop(std::move(impl)));
  return s;
}

Status LiveLoop::SetImage(std::string_view name, const ImageView& frame, double stamp_s) {
  Slot* slot = nullptr;
  Status s = impl_->Find(name, true, &slot);
  if (!s.ok()) return s;
  const size_t row = static_cast<size_t>(std::max(frame.width, 0)) *
                     static_cast<size_t>(std::max(frame.channels, 0));
  if (frame.height <= 0 || frame.width <= 0 || frame.channels <= 0) {
    s = Status(StatusCode::kInvalidArgument, "frame is " + std::to_string(frame.height) + "x" +
                                                 std::to_string(frame.width) + "x" +
                                                 std::to_string(frame.channels));
  } else if (frame.row_stride != 0 && frame.row_stride < row) {
    s = Status(StatusCode::kInvalidArgument,
               "row_stride " + std::to_string(frame.row_stride) + " is shorter than a row");
  }
  s = impl_->Accept(slot, s, frame.data, stamp_s);
  if (!s.ok()) return s;
  const size_t stride = frame.row_stride != 0 ? frame.row_stride : row;
  slot->bytes.resize(row * static_cast<size_t>(frame.height));
  for (int y = 0; y < frame.height; ++y)
    std::memcpy(slot->bytes.data() + row * y, frame.data + stride * y, row);
  ImageView& view = impl_->obs_.images[slot->index];
  view = frame;
  view.data = slot->bytes.data();
  view.row_stride = 0;
  return s;
}

Status LiveLoop::SetLowDim(std::string_view name, const float* data, int size, double stamp_s) {
  Slot* slot = nullptr;
  Status s = impl_->Find(name, false, &slot);
  if (!s.ok()) return s;
  const int dim = impl_->policy_->config().low_dim[slot->index].dim;
  if (size != dim)
    s = Status(
        StatusCode::kInvalidArgument,
        "got " + std::to_string(size) + " values, the policy expects " + std::to_string(dim));
  s = impl_->Accept(slot, s, data, stamp_s);
  if (!s.ok()) return s;
  slot->values.assign(data, data + size);
  impl_->obs_.low_dim[slot->index] = slot->values.data();
  impl_->obs_.low_dim_size[slot->index] = size;
  return s;
}

void LiveLoop::Tick(LiveTick* out) { impl_->Tick(out); }
void LiveLoop::Reset() { impl_->Reset(); }
const LiveCounters& LiveLoop::counters() const { return impl_->counters_; }
const Observation& LiveLoop::observation() const { return impl_->obs_; }
const Policy& LiveLoop::policy() const { return *impl_->policy_; }
Policy& LiveLoop::policy() { return *impl_->policy_; }
const LiveLoopOptions& LiveLoop::options() const { return impl_->options_; }

}  // namespace hydra
