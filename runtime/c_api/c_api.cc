// The C API (include/hydra/c_api.h) over the public C++ API.
//
// Every entry point that returns a hydra_status runs its body in Run(),
// which catches any exception; the void and value getters only read fields
// and cannot throw.
#include "hydra/c_api.h"

#include <cstddef>
#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <string>
#include <unordered_set>

#include "hydra/control_clock.h"
#include "hydra/live_loop.h"
#include "hydra/log.h"
#include "hydra/mode_machine.h"
#include "hydra/observation.h"
#include "hydra/policy.h"
#include "hydra/policy_output.h"
#include "hydra/pose.h"
#include "hydra/scene.h"
#include "hydra/segment_checker.h"
#include "hydra/status.h"

using hydra::Status;
using hydra::StatusCode;

static_assert(HYDRA_OK == static_cast<int>(StatusCode::kOk) &&
                  HYDRA_INVALID_ARGUMENT == static_cast<int>(StatusCode::kInvalidArgument) &&
                  HYDRA_CORRUPT == static_cast<int>(StatusCode::kCorrupt) &&
                  HYDRA_UNSUPPORTED == static_cast<int>(StatusCode::kUnsupported) &&
                  HYDRA_NOT_FOUND == static_cast<int>(StatusCode::kNotFound) &&
                  HYDRA_IO_ERROR == static_cast<int>(StatusCode::kIoError) &&
                  HYDRA_FAILED_PRECONDITION == static_cast<int>(StatusCode::kFailedPrecondition),
              "hydra_status mirrors hydra::StatusCode");
static_assert(HYDRA_MAX_ACTION_DIM == hydra::kMaxActionDim);
static_assert(HYDRA_LOG_WARNING == static_cast<int>(hydra::LogLevel::kWarning));
// The C enums are cast to and from their C++ twins: same order, same values.
static_assert(HYDRA_SEGMENT_OUTSIDE_WORKSPACE ==
              static_cast<int>(hydra::SegmentVerdict::kOutsideWorkspace));
static_assert(HYDRA_COMMAND_HOLD == static_cast<int>(hydra::CommandSource::kHold));
static_assert(HYDRA_RELEASE_INVALID_INPUT == static_cast<int>(hydra::ReleaseReason::kInvalidInput));
static_assert(HYDRA_REJECT_CHECK_FAILED == static_cast<int>(hydra::LatchRejection::kCheckFailed));
static_assert(HYDRA_HOLD_UNSAFE == static_cast<int>(hydra::HoldReason::kUnsafe) &&
              HYDRA_HOLD_REASONS == hydra::kHoldReasons);

struct hydra_policy {
  std::unique_ptr<hydra::Policy> owned;  // null in a live loop's view of its policy
  hydra::Policy* policy = nullptr;
  hydra::InputMap inputs;  // the views set so far
  bool stepped = false;    // the last step succeeded: gmm_means/gmm_logits are its outputs
};

struct hydra_scene {
  hydra::Scene scene;
};

namespace {

// A scene's obstacle names, so a check result can point at a string that
// lives as long as the checker (node-based: the strings never move).
class ObstacleNames {
 public:
  explicit ObstacleNames(const hydra::Scene& scene) {
    for (const hydra::ScenePart& part : scene.obstacles) names_.insert(part.name);
  }
  const char* Find(const std::string& name) const {
    if (name.empty()) return nullptr;
    const auto it = names_.find(name);
    return it == names_.end() ? nullptr : it->c_str();
  }

 private:
  std::unordered_set<std::string> names_;
};

// A ControlClock over a C callback.
class CallbackClock : public hydra::ControlClock {
 public:
  CallbackClock(hydra_clock_fn fn, void* user) : fn_(fn), user_(user) {}
  double Now() override { return fn_(user_); }

 private:
  hydra_clock_fn fn_;
  void* user_;
};

}  // namespace

struct hydra_segment_checker {
  std::unique_ptr<hydra::SegmentChecker> checker;
  std::unique_ptr<ObstacleNames> names;
};

struct hydra_mode_machine {
  hydra::ManualClock clock;  // set from each tick's time_s
  const hydra_segment_checker* checker = nullptr;
  std::unique_ptr<hydra::ModeMachine> machine;
  std::string detail;  // the last tick's event detail
};

struct hydra_live_loop {
  std::unique_ptr<CallbackClock> clock;  // null: the loop's SteadyClock
  std::unique_ptr<ObstacleNames> names;  // null without a scene
  std::unique_ptr<hydra::LiveLoop> loop;
  hydra::LiveTick tick;  // the last tick (its strings back the C result's)
  hydra_policy policy;   // a view of the loop's policy for hydra_policy_input / _get_info
};

namespace {

thread_local std::string last_error;
// Points into last_error, or at a literal when even copying the message failed.
thread_local const char* last_error_text = "";

// Records "function: detail" (just `detail` without a function) as this
// thread's last error.
void SetLastError(const char* function, const char* detail) noexcept {
  try {
    last_error = function == nullptr ? std::string(detail) : std::string(function) + ": " + detail;
    last_error_text = last_error.c_str();
  } catch (...) {
    last_error_text = "out of memory while recording an error";
  }
}

hydra_status Finish(const Status& s) noexcept {
  if (s.ok()) {
    last_error.clear();
    last_error_text = "";
    return HYDRA_OK;
  }
  SetLastError(nullptr, s.message().c_str());
  return static_cast<hydra_status>(s.code());
}

// Runs body(function) (returning a hydra::Status) with no exception escaping.
template <typename Body>
hydra_status Run(const char* function, Body&& body) noexcept {
  try {
    return Finish(body(function));
  } catch (const std::bad_alloc&) {
    SetLastError(function, "out of memory");
  } catch (const std::exception& e) {
    SetLastError(function, e.what());
  } catch (...) {
    SetLastError(function, "unknown exception");
  }
  return HYDRA_INTERNAL;
}

Status NullArgument(const char* function, const char* argument) {
  return Status(StatusCode::kInvalidArgument, std::string(function) + ": " + argument + " is NULL");
}

hydra::Pose ToPose(const hydra_pose& p) {
  hydra::Pose pose;
  std::memcpy(pose.position.data(), p.position, sizeof(p.position));
  std::memcpy(pose.quat_xyzw.data(), p.quat_xyzw, sizeof(p.quat_xyzw));
  return pose;
}

hydra_pose FromPose(const hydra::Pose& pose) {
  hydra_pose p;
  std::memcpy(p.position, pose.position.data(), sizeof(p.position));
  std::memcpy(p.quat_xyzw, pose.quat_xyzw.data(), sizeof(p.quat_xyzw));
  return p;
}

hydra_segment_check FromCheck(const hydra::SegmentCheck& check, const ObstacleNames* names) {
  hydra_segment_check c;
  c.verdict = static_cast<hydra_segment_verdict>(check.verdict);
  c.safe = check.safe();
  c.piece = check.piece;
  c.time_of_contact = check.time_of_contact;
  c.obstacle = names == nullptr ? nullptr : names->Find(check.obstacle);
  return c;
}

// `detail` backs the event's detail string until the next tick.
void FromTickResult(const hydra::TickResult& r, const ObstacleNames* names,
                    const std::string& detail, hydra_tick_result* out) {
  out->command.source = static_cast<hydra_command_source>(r.command.source);
  out->command.action_dim = r.command.action_dim;
  std::memcpy(out->command.action, r.command.action.data(), sizeof(out->command.action));
  const hydra::StepEvent& e = r.event;
  hydra_step_event& c = out->event;
  c.mode = e.mode;
  c.latched = e.latched;
  c.latched_now = e.latched_now;
  c.shortened = e.shortened;
  c.waypoint = FromPose(e.waypoint);
  c.release = static_cast<hydra_release_reason>(e.release);
  c.rejection = static_cast<hydra_latch_rejection>(e.rejection);
  c.check = FromCheck(e.check, names);
  c.detail = detail.c_str();
  c.segment_ticks = e.segment_ticks;
  c.segment_seconds = e.segment_seconds;
}

hydra::PolicyOutput ToPolicyOutput(const hydra_policy_output& o) {
  hydra::PolicyOutput out;
  out.has_mode = o.has_mode;
  std::memcpy(out.mode_logits.data(), o.mode_logits, sizeof(o.mode_logits));
  out.action_dim = o.action_dim;
  std::memcpy(out.action.data(), o.action, sizeof(o.action));
  out.has_waypoint = o.has_waypoint;
  std::memcpy(out.waypoint_position.data(), o.waypoint_position, sizeof(o.waypoint_position));
  std::memcpy(out.waypoint_quat_xyzw.data(), o.waypoint_quat_xyzw, sizeof(o.waypoint_quat_xyzw));
  out.has_waypoint_gripper = o.has_waypoint_gripper;
  out.waypoint_gripper = o.waypoint_gripper;
  return out;
}

// The caller's options over the defaults: a struct_size below ours (an
// older caller) reads only the fields it has. `init` fills the defaults.
template <typename Options>
Status ReadSizedOptions(const char* function, const Options* given, void (*init)(Options*),
                        Options* out) {
  init(out);
  if (given == nullptr) return Status::Ok();
  constexpr size_t kFirstField = sizeof(size_t);
  if (given->struct_size <= kFirstField || given->struct_size > sizeof(Options)) {
    return Status(StatusCode::kInvalidArgument,
                  std::string(function) + ": options struct_size " +
                      std::to_string(given->struct_size) + " is not one this library (" +
                      std::to_string(sizeof(Options)) +
                      " bytes) knows; fill the options with their _init function");
  }
  std::memcpy(static_cast<void*>(out), given, given->struct_size);
  out->struct_size = sizeof(Options);
  return Status::Ok();
}

// The caller's options (NULL: the defaults), their struct_size checked.
Status ToOptions(const char* function, const hydra_policy_options* options,
                 hydra::PolicyOptions* out) {
  hydra_policy_options o;
  const Status s = ReadSizedOptions(function, options, hydra_policy_options_init, &o);
  if (!s.ok()) return s;
  out->threads = o.threads;
  out->reference_kernels = o.reference_kernels;
  out->lock_memory = o.lock_memory;
  out->pin_first_cpu = o.pin_first_cpu;
  return s;
}

// A frame view; `encoding` NULL means the configured one.
Status ToImageView(const uint8_t* data, int height, int width, size_t row_stride,
                   const char* encoding, hydra::ImageView* out) {
  hydra::PixelEncoding e = hydra::PixelEncoding::kConfigured;
  if (encoding != nullptr) {
    const Status s = hydra::ParsePixelEncoding(encoding, &e);
    if (!s.ok()) return s;
  }
  *out = hydra::ImageView{data, height, width, hydra::PixelEncodingChannels(e), row_stride, e};
  return Status::Ok();
}

hydra_policy_output FromPolicyOutput(const hydra::PolicyOutput& o) {
  hydra_policy_output out;
  out.has_mode = o.has_mode;
  std::memcpy(out.mode_logits, o.mode_logits.data(), sizeof(out.mode_logits));
  out.mode = o.Mode();
  out.action_dim = o.action_dim;
  std::memcpy(out.action, o.action.data(), sizeof(out.action));
  out.has_waypoint = o.has_waypoint;
  std::memcpy(out.waypoint_position, o.waypoint_position.data(), sizeof(out.waypoint_position));
  std::memcpy(out.waypoint_quat_xyzw, o.waypoint_quat_xyzw.data(), sizeof(out.waypoint_quat_xyzw));
  out.has_waypoint_gripper = o.has_waypoint_gripper;
  out.waypoint_gripper = o.waypoint_gripper;
  return out;
}

hydra::WaypointControllerParams ToControllerParams(const hydra_controller_params& p) {
  hydra::WaypointControllerParams params;
  params.max_pos_step = p.max_pos_step;
  params.max_rot_step = p.max_rot_step;
  params.pos_tolerance = p.pos_tolerance;
  params.rot_tolerance = p.rot_tolerance;
  params.normalized_output = p.normalized_output;
  params.pos_scale = p.pos_scale;
  params.rot_scale = p.rot_scale;
  return params;
}

hydra::ModeMachineConfig ToModeMachineConfig(const hydra_mode_machine_config& config) {
  hydra::ModeMachineConfig c;
  c.controller = ToControllerParams(config.controller);
  c.mode_rule.kind = config.mode_rule == HYDRA_MODE_RULE_HYSTERESIS
                         ? hydra::ModeRuleConfig::Kind::kHysteresis
                         : hydra::ModeRuleConfig::Kind::kArgmax;
  c.mode_rule.enter_sparse = config.enter_sparse;
  c.mode_rule.exit_sparse = config.exit_sparse;
  c.timeout_s = config.timeout_s;
  c.unsafe = config.unsafe == HYDRA_UNSAFE_SHORTEN ? hydra::UnsafePolicy::kShorten
                                                   : hydra::UnsafePolicy::kReject;
  c.recheck_while_following = config.recheck_while_following;
  return c;
}

}  // namespace

extern "C" {

const char* hydra_status_name(hydra_status status) {
  if (status == HYDRA_INTERNAL) return "internal";
  if (status < HYDRA_OK || status > HYDRA_FAILED_PRECONDITION) return "unknown";
  return hydra::StatusCodeName(static_cast<StatusCode>(status));
}

const char* hydra_last_error(void) { return last_error_text; }

// ---- Policy ----

const char* hydra_version(void) { return hydra::Version(); }

void hydra_set_log_callback(hydra_log_fn callback, void* user) {
  // The C callback and its user pointer ride in a static the trampoline reads.
  static hydra_log_fn c_callback = nullptr;
  static void* c_user = nullptr;
  c_callback = callback;
  c_user = user;
  if (callback == nullptr) return hydra::SetLogCallback(nullptr, nullptr);
  hydra::SetLogCallback(
      [](hydra::LogLevel level, const char* message, void*) {
        c_callback(static_cast<hydra_log_level>(level), message, c_user);
      },
      nullptr);
}

void hydra_policy_options_init(hydra_policy_options* options) {
  if (options == nullptr) return;
  const hydra::PolicyOptions o;
  options->struct_size = sizeof(*options);
  options->threads = o.threads;
  options->reference_kernels = o.reference_kernels;
  options->lock_memory = o.lock_memory;
  options->pin_first_cpu = o.pin_first_cpu;
}

hydra_status hydra_policy_load(const char* path, const hydra_policy_options* options,
                               hydra_policy** out) {
  return Run(__func__, [&](const char* fn) {
    if (path == nullptr) return NullArgument(fn, "path");
    if (out == nullptr) return NullArgument(fn, "out");
    auto p = std::make_unique<hydra_policy>();
    hydra::PolicyOptions o;
    Status s = ToOptions(fn, options, &o);
    if (!s.ok()) return s;
    s = hydra::Policy::Load(path, o, &p->owned);
    p->policy = p->owned.get();
    if (s.ok()) *out = p.release();
    return s;
  });
}

hydra_status hydra_policy_load_from_memory(const void* data, size_t bytes,
                                           const hydra_policy_options* options,
                                           hydra_policy** out) {
  return Run(__func__, [&](const char* fn) {
    if (data == nullptr) return NullArgument(fn, "data");
    if (out == nullptr) return NullArgument(fn, "out");
    auto p = std::make_unique<hydra_policy>();
    hydra::PolicyOptions o;
    Status s = ToOptions(fn, options, &o);
    if (!s.ok()) return s;
    s = hydra::Policy::LoadFromMemory(data, bytes, o, &p->owned);
    p->policy = p->owned.get();
    if (s.ok()) *out = p.release();
    return s;
  });
}

void hydra_policy_free(hydra_policy* policy) { delete policy; }

int hydra_policy_input_count(const hydra_policy* policy) {
  return policy == nullptr ? 0 : static_cast<int>(policy->policy->inputs().size());
}

hydra_status hydra_policy_input(const hydra_policy* policy, int index, hydra_input_info* out) {
  return Run(__func__, [&](const char* fn) {
    if (policy == nullptr) return NullArgument(fn, "policy");
    if (out == nullptr) return NullArgument(fn, "out");
    const std::vector<hydra::InputSpec>& inputs = policy->policy->inputs();
    if (index < 0 || static_cast<size_t>(index) >= inputs.size()) {
      return Status(StatusCode::kInvalidArgument, std::string(fn) + ": index " +
                                                      std::to_string(index) + " outside [0, " +
                                                      std::to_string(inputs.size()) + ")");
    }
    const hydra::InputSpec& spec = inputs[static_cast<size_t>(index)];
    hydra_input_info info{};
    info.name = spec.name.c_str();
    info.kind =
        spec.kind == hydra::InputSpec::Kind::kImage ? HYDRA_INPUT_IMAGE : HYDRA_INPUT_LOW_DIM;
    info.rank = static_cast<int>(spec.shape.size());
    std::copy(spec.shape.begin(), spec.shape.end(), info.shape);
    info.encoding = spec.encoding.c_str();
    info.crop_height = spec.crop_height;
    info.crop_width = spec.crop_width;
    *out = info;
    return Status::Ok();
  });
}

hydra_status hydra_policy_set_image(hydra_policy* policy, const char* name, const uint8_t* data,
                                    int height, int width, size_t row_stride) {
  return hydra_policy_set_frame(policy, name, data, height, width, row_stride, nullptr);
}

hydra_status hydra_policy_set_frame(hydra_policy* policy, const char* name, const uint8_t* data,
                                    int height, int width, size_t row_stride,
                                    const char* encoding) {
  return Run(__func__, [&](const char* fn) {
    if (policy == nullptr) return NullArgument(fn, "policy");
    if (name == nullptr) return NullArgument(fn, "name");
    if (data == nullptr) return NullArgument(fn, "data");
    hydra::ImageView view;
    const hydra::InputSpec* spec = nullptr;
    Status s = ToImageView(data, height, width, row_stride, encoding, &view);
    if (s.ok()) s = policy->policy->FindInput(name, &spec, hydra::InputSpec::Kind::kImage);
    if (s.ok()) policy->inputs.SetImage(name, view);
    return s;
  });
}

hydra_status hydra_policy_set_low_dim(hydra_policy* policy, const char* name, const float* data,
                                      int size) {
  return Run(__func__, [&](const char* fn) {
    if (policy == nullptr) return NullArgument(fn, "policy");
    if (name == nullptr) return NullArgument(fn, "name");
    if (data == nullptr) return NullArgument(fn, "data");
    const hydra::InputSpec* spec = nullptr;
    Status s = policy->policy->FindInput(name, &spec, hydra::InputSpec::Kind::kLowDim);
    if (s.ok()) policy->inputs.SetLowDim(name, data, size);
    return s;
  });
}

hydra_status hydra_policy_step(hydra_policy* policy, hydra_policy_output* out) {
  return Run(__func__, [&](const char* fn) {
    if (policy == nullptr) return NullArgument(fn, "policy");
    if (out == nullptr) return NullArgument(fn, "out");
    hydra::PolicyOutput o;
    Status s = policy->policy->Step(policy->inputs, &o);
    policy->stepped = s.ok();
    if (s.ok()) *out = FromPolicyOutput(o);
    return s;
  });
}

void hydra_policy_reset(hydra_policy* policy) {
  if (policy == nullptr) return;
  policy->policy->Reset();
  policy->stepped = false;
}

int64_t hydra_policy_tick(const hydra_policy* policy) {
  return policy == nullptr ? 0 : policy->policy->tick();
}

void hydra_policy_get_info(const hydra_policy* policy, hydra_policy_info* out) {
  if (policy == nullptr || out == nullptr) return;
  const hydra::ModelConfig& c = policy->policy->config();
  out->action_dim = c.action_dim;
  out->has_mode = c.has_mode_head;
  out->has_waypoint = c.has_sparse_head;
  out->waypoint_dim = c.has_sparse_head ? c.waypoint_dim() : 0;
  out->gmm_modes = c.gmm ? c.gmm_modes : 0;
  out->reset_every = c.reset_every;
  out->arena_bytes = policy->policy->arena_bytes();
  out->weight_bytes = policy->policy->weight_bytes();
}

const char* hydra_policy_metadata(const hydra_policy* policy) {
  return policy == nullptr ? nullptr : policy->policy->metadata().c_str();
}

const float* hydra_policy_gmm_means(const hydra_policy* policy) {
  return policy != nullptr && policy->stepped ? policy->policy->gmm_means() : nullptr;
}

const float* hydra_policy_gmm_logits(const hydra_policy* policy) {
  return policy != nullptr && policy->stepped ? policy->policy->gmm_logits() : nullptr;
}

// ---- Scene and segment checker ----

hydra_status hydra_scene_load(const char* path, hydra_scene** out) {
  return Run(__func__, [&](const char* fn) {
    if (path == nullptr) return NullArgument(fn, "path");
    if (out == nullptr) return NullArgument(fn, "out");
    auto scene = std::make_unique<hydra_scene>();
    Status s = hydra::LoadSceneFile(path, &scene->scene);
    if (s.ok()) *out = scene.release();
    return s;
  });
}

hydra_status hydra_scene_parse(const char* json, size_t length, hydra_scene** out) {
  return Run(__func__, [&](const char* fn) {
    if (json == nullptr) return NullArgument(fn, "json");
    if (out == nullptr) return NullArgument(fn, "out");
    auto scene = std::make_unique<hydra_scene>();
    Status s = hydra::ParseScene(std::string_view(json, length), &scene->scene);
    if (s.ok()) *out = scene.release();
    return s;
  });
}

void hydra_scene_free(hydra_scene* scene) { delete scene; }

hydra_status hydra_segment_checker_create(const hydra_scene* scene, double margin,
                                          hydra_segment_checker** out) {
  return Run(__func__, [&](const char* fn) {
    if (scene == nullptr) return NullArgument(fn, "scene");
    if (out == nullptr) return NullArgument(fn, "out");
    auto checker = std::make_unique<hydra_segment_checker>();
    Status s = hydra::SegmentChecker::Create(scene->scene, hydra::SegmentCheckerOptions{margin},
                                             &checker->checker);
    if (!s.ok()) return s;
    checker->names = std::make_unique<ObstacleNames>(scene->scene);
    *out = checker.release();
    return s;
  });
}

void hydra_segment_checker_free(hydra_segment_checker* checker) { delete checker; }

const char* hydra_segment_verdict_name(hydra_segment_verdict verdict) {
  return hydra::SegmentVerdictName(static_cast<hydra::SegmentVerdict>(verdict));
}

hydra_status hydra_segment_checker_check(const hydra_segment_checker* checker,
                                         const hydra_pose* from, const hydra_pose* to,
                                         hydra_segment_check* out) {
  return Run(__func__, [&](const char* fn) {
    if (checker == nullptr) return NullArgument(fn, "checker");
    if (from == nullptr) return NullArgument(fn, "from");
    if (to == nullptr) return NullArgument(fn, "to");
    if (out == nullptr) return NullArgument(fn, "out");
    hydra::SegmentCheck check;
    Status s = checker->checker->CheckSegment(ToPose(*from), ToPose(*to), &check);
    if (s.ok()) *out = FromCheck(check, checker->names.get());
    return s;
  });
}

// ---- Mode machine ----

void hydra_controller_params_init(hydra_controller_params* params, hydra_controller_preset preset) {
  if (params == nullptr) return;
  const hydra::WaypointControllerParams p = preset == HYDRA_CONTROLLER_SIM
                                                ? hydra::WaypointControllerParams::Sim()
                                                : hydra::WaypointControllerParams::RealRobot();
  params->max_pos_step = p.max_pos_step;
  params->max_rot_step = p.max_rot_step;
  params->pos_tolerance = p.pos_tolerance;
  params->rot_tolerance = p.rot_tolerance;
  params->normalized_output = p.normalized_output;
  params->pos_scale = p.pos_scale;
  params->rot_scale = p.rot_scale;
}

void hydra_mode_machine_config_init(hydra_mode_machine_config* config) {
  if (config == nullptr) return;
  const hydra::ModeMachineConfig c;
  hydra_controller_params_init(&config->controller, HYDRA_CONTROLLER_REAL_ROBOT);
  config->mode_rule = c.mode_rule.kind == hydra::ModeRuleConfig::Kind::kHysteresis
                          ? HYDRA_MODE_RULE_HYSTERESIS
                          : HYDRA_MODE_RULE_ARGMAX;
  config->enter_sparse = c.mode_rule.enter_sparse;
  config->exit_sparse = c.mode_rule.exit_sparse;
  config->timeout_s = c.timeout_s;
  config->unsafe =
      c.unsafe == hydra::UnsafePolicy::kShorten ? HYDRA_UNSAFE_SHORTEN : HYDRA_UNSAFE_REJECT;
  config->recheck_while_following = c.recheck_while_following;
}

hydra_status hydra_mode_machine_create(const hydra_mode_machine_config* config,
                                       const hydra_segment_checker* checker,
                                       hydra_mode_machine** out) {
  return Run(__func__, [&](const char* fn) {
    if (config == nullptr) return NullArgument(fn, "config");
    if (out == nullptr) return NullArgument(fn, "out");
    auto machine = std::make_unique<hydra_mode_machine>();
    machine->checker = checker;
    Status s = hydra::ModeMachine::Create(ToModeMachineConfig(*config), &machine->clock,
                                          checker == nullptr ? nullptr : checker->checker.get(),
                                          &machine->machine);
    if (s.ok()) *out = machine.release();
    return s;
  });
}

void hydra_mode_machine_free(hydra_mode_machine* machine) { delete machine; }

const char* hydra_command_source_name(hydra_command_source source) {
  return hydra::CommandSourceName(static_cast<hydra::CommandSource>(source));
}

const char* hydra_release_reason_name(hydra_release_reason reason) {
  return hydra::ReleaseReasonName(static_cast<hydra::ReleaseReason>(reason));
}

const char* hydra_latch_rejection_name(hydra_latch_rejection rejection) {
  return hydra::LatchRejectionName(static_cast<hydra::LatchRejection>(rejection));
}

hydra_status hydra_mode_machine_tick(hydra_mode_machine* machine, const hydra_policy_output* policy,
                                     const hydra_pose* current, double time_s,
                                     hydra_tick_result* out) {
  return Run(__func__, [&](const char* fn) {
    if (machine == nullptr) return NullArgument(fn, "machine");
    if (policy == nullptr) return NullArgument(fn, "policy");
    if (current == nullptr) return NullArgument(fn, "current");
    if (out == nullptr) return NullArgument(fn, "out");
    machine->clock.Set(time_s);
    hydra::TickResult r;
    const Status s = machine->machine->Tick(ToPolicyOutput(*policy), ToPose(*current), &r);
    machine->detail = r.event.detail;
    FromTickResult(r, machine->checker == nullptr ? nullptr : machine->checker->names.get(),
                   machine->detail, out);
    return s;
  });
}

void hydra_mode_machine_reset(hydra_mode_machine* machine) {
  if (machine != nullptr) machine->machine->Reset();
}

bool hydra_mode_machine_latched(const hydra_mode_machine* machine) {
  return machine != nullptr && machine->machine->latched();
}

// ---- Live loop ----

const char* hydra_hold_reason_name(hydra_hold_reason reason) {
  return hydra::HoldReasonName(static_cast<hydra::HoldReason>(reason));
}

void hydra_live_loop_options_init(hydra_live_loop_options* options) {
  if (options == nullptr) return;
  const hydra::LiveLoopOptions o;
  std::memset(static_cast<void*>(options), 0, sizeof(*options));
  options->struct_size = sizeof(*options);
  hydra_policy_options_init(&options->policy);
  hydra_mode_machine_config_init(&options->machine);
  options->tick_seconds = o.tick_seconds;
  options->max_age_s = o.max_age_s;
  options->max_skew_s = o.max_skew_s;
  options->deadline_s = o.deadline_s;
}

hydra_status hydra_live_loop_create(const char* blob_path, const hydra_live_loop_options* options,
                                    hydra_live_loop** out) {
  return Run(__func__, [&](const char* fn) {
    if (blob_path == nullptr) return NullArgument(fn, "blob_path");
    if (out == nullptr) return NullArgument(fn, "out");
    hydra_live_loop_options o;
    Status s = ReadSizedOptions(fn, options, hydra_live_loop_options_init, &o);
    if (!s.ok()) return s;
    auto loop = std::make_unique<hydra_live_loop>();
    std::unique_ptr<hydra::Policy> policy;
    hydra::PolicyOptions po;
    s = ToOptions(fn, &o.policy, &po);
    if (s.ok()) s = hydra::Policy::Load(blob_path, po, &policy);
    if (!s.ok()) return s;
    std::unique_ptr<hydra::SegmentChecker> checker;
    if (o.scene_path != nullptr && o.scene_path[0] != '\0') {
      hydra::Scene scene;
      s = hydra::LoadSceneFile(o.scene_path, &scene);
      if (s.ok())
        s = hydra::SegmentChecker::Create(scene, hydra::SegmentCheckerOptions{o.margin}, &checker);
      if (!s.ok()) return s;
      loop->names = std::make_unique<ObstacleNames>(scene);
    }
    hydra::LiveLoopOptions lo;
    lo.machine = ToModeMachineConfig(o.machine);
    lo.tick_seconds = o.tick_seconds;
    lo.max_age_s = o.max_age_s;
    lo.max_skew_s = o.max_skew_s;
    lo.deadline_s = o.deadline_s;
    if (o.clock != nullptr) {
      loop->clock = std::make_unique<CallbackClock>(o.clock, o.clock_user);
      lo.clock = loop->clock.get();
    }
    s = hydra::LiveLoop::Create(std::move(policy), std::move(checker), lo, &loop->loop);
    if (!s.ok()) return s;
    loop->policy.policy = &loop->loop->policy();
    *out = loop.release();
    return s;
  });
}

void hydra_live_loop_free(hydra_live_loop* loop) { delete loop; }

hydra_status hydra_live_loop_set_image(hydra_live_loop* loop, const char* name, const uint8_t* data,
                                       int height, int width, size_t row_stride,
                                       const char* encoding, double stamp_s) {
  return Run(__func__, [&](const char* fn) {
    if (loop == nullptr) return NullArgument(fn, "loop");
    if (name == nullptr) return NullArgument(fn, "name");
    hydra::ImageView view;
    Status s = ToImageView(data, height, width, row_stride, encoding, &view);
    return s.ok() ? loop->loop->SetImage(name, view, stamp_s) : s;
  });
}

hydra_status hydra_live_loop_set_low_dim(hydra_live_loop* loop, const char* name, const float* data,
                                         int size, double stamp_s) {
  return Run(__func__, [&](const char* fn) {
    if (loop == nullptr) return NullArgument(fn, "loop");
    if (name == nullptr) return NullArgument(fn, "name");
    return loop->loop->SetLowDim(name, data, size, stamp_s);
  });
}

hydra_status hydra_live_loop_tick(hydra_live_loop* loop, hydra_live_tick* out) {
  return Run(__func__, [&](const char* fn) {
    if (loop == nullptr) return NullArgument(fn, "loop");
    if (out == nullptr) return NullArgument(fn, "out");
    hydra::LiveTick& t = loop->tick;
    loop->loop->Tick(&t);
    out->hold = static_cast<hydra_hold_reason>(t.hold);
    FromTickResult(t.result, loop->names.get(), t.result.event.detail, &out->result);
    out->output = FromPolicyOutput(t.output);
    out->detail = t.detail.c_str();
    out->start_s = t.start_s;
    out->elapsed_s = t.elapsed_s;
    out->tick = t.tick;
    return Status::Ok();
  });
}

void hydra_live_loop_reset(hydra_live_loop* loop) {
  if (loop != nullptr) loop->loop->Reset();
}

void hydra_live_loop_get_counters(const hydra_live_loop* loop, hydra_live_counters* out) {
  if (loop == nullptr || out == nullptr) return;
  const hydra::LiveCounters& c = loop->loop->counters();
  out->ticks = c.ticks;
  std::copy(c.by.begin(), c.by.end(), out->by_reason);
}

const hydra_policy* hydra_live_loop_policy(const hydra_live_loop* loop) {
  return loop == nullptr ? nullptr : &loop->policy;
}

}  // extern "C"
