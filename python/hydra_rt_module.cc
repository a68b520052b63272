// hydra_rt: the Python binding of the public C++ API (include/hydra/*.h).
//
//   import hydra_rt
//   policy = hydra_rt.Policy("model.hblob")
//   out = policy.step({"image": frame, "ee_position": pos})   # numpy arrays by input name
//   machine = hydra_rt.ModeMachine(checker=hydra_rt.SegmentChecker(hydra_rt.Scene.load("s.json")))
//   result = machine.tick(out, current_pose, time_s)
//
// Errors raise ValueError for bad caller input (hydra's kInvalidArgument) and
// hydra_rt.Error (a RuntimeError) otherwise, with the hydra Status message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hydra/control_clock.h"
#include "hydra/episode_recorder.h"
#include "hydra/live_loop.h"
#include "hydra/log.h"
#include "hydra/mode_machine.h"
#include "hydra/policy.h"
#include "hydra/pose.h"
#include "hydra/scene.h"
#include "hydra/segment_checker.h"
#include "hydra/status.h"
#include "hydra/version.h"

namespace py = pybind11;
using namespace pybind11::literals;

namespace {

// hydra_rt.Error: any failure that is not the caller's bad input.
struct HydraError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void ThrowIfError(const hydra::Status& s) {
  if (s.ok()) return;
  if (s.code() == hydra::StatusCode::kInvalidArgument) throw py::value_error(s.message());
  throw HydraError(s.message());
}

std::string ShapeOf(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    s += (i ? ", " : "") + std::to_string(a.shape(i));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A pose from 7 numbers [x, y, z, qx, qy, qz, qw].
hydra::Pose ToPose(const py::object& obj, const char* what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1 || a.shape(0) != 7) {
    throw py::value_error(std::string(what) + ": expected 7 numbers [x, y, z, qx, qy, qz, qw]" +
                          (a ? ", got shape " + ShapeOf(a) : std::string()));
  }
  hydra::Pose p;
  for (int i = 0; i < 3; ++i) p.position[i] = a.at(i);
  for (int i = 0; i < 4; ++i) p.quat_xyzw[i] = a.at(3 + i);
  return p;
}

py::array_t<double> FromPose(const hydra::Pose& p) {
  py::array_t<double> a(7);
  double* d = a.mutable_data();
  for (int i = 0; i < 3; ++i) d[i] = p.position[i];
  for (int i = 0; i < 4; ++i) d[3 + i] = p.quat_xyzw[i];
  return a;
}

// ---- PolicyOutput ----

// One step's outputs as hydra::Policy::OutputArrays names and shapes them
// (the layout `hydra-rt run` writes per tick); the Python arrays view them.
struct Output {
  std::vector<hydra::OutputArray> arrays;

  static Output From(const hydra::PolicyOutput& o, const hydra::Policy& policy) {
    return Output{policy.OutputArrays(&o)};
  }

  const hydra::OutputArray* Find(const char* name) const {
    for (const hydra::OutputArray& a : arrays)
      if (a.name == name) return &a;
    return nullptr;
  }

  // What a mode machine reads, from the arrays (as the views left them).
  hydra::PolicyOutput ToPolicyOutput() const {
    hydra::PolicyOutput o;
    if (const hydra::OutputArray* a = Find("action")) {
      o.action_dim = static_cast<int>(a->values.size());
      std::copy(a->values.begin(), a->values.end(), o.action.begin());
    }
    if (const hydra::OutputArray* m = Find("mode_logits")) {
      o.has_mode = true;
      std::copy(m->values.begin(), m->values.end(), o.mode_logits.begin());
    }
    if (const hydra::OutputArray* w = Find("waypoint")) {
      const std::vector<float>& v = w->values;
      o.has_waypoint = true;
      std::copy(v.begin(), v.begin() + 3, o.waypoint_position.begin());
      std::copy(v.begin() + 3, v.begin() + 7, o.waypoint_quat_xyzw.begin());
      o.has_waypoint_gripper = v.size() == 8;
      if (o.has_waypoint_gripper) o.waypoint_gripper = v[7];
    }
    return o;
  }
};

// The output `name` of the Output behind `self` as a float32 view of its
// storage (kept alive by the view), or None when it has none.
py::object OutputView(const py::object& self, const char* name) {
  const hydra::OutputArray* a = self.cast<const Output&>().Find(name);
  if (a == nullptr) return py::none();
  return py::array_t<float>(std::vector<py::ssize_t>(a->shape.begin(), a->shape.end()),
                            a->values.data(), self);
}

// A 1-D array of at most `max` numbers as output `name` (copied).
hydra::OutputArray CopyFloats(const char* name, const py::object& obj, size_t max) {
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1 || static_cast<size_t>(a.shape(0)) > max) {
    throw py::value_error(std::string(name) + ": expected a 1-D array of at most " +
                          std::to_string(max) + " numbers" +
                          (a ? ", got shape " + ShapeOf(a) : std::string()));
  }
  return {
      name, {static_cast<int>(a.shape(0))}, std::vector<float>(a.data(), a.data() + a.shape(0))};
}

Output MakeOutput(const py::object& action, const py::object& mode_logits,
                  const py::object& waypoint) {
  Output out;
  out.arrays.push_back(CopyFloats("action", action, hydra::kMaxActionDim));
  if (!mode_logits.is_none()) {
    out.arrays.push_back(CopyFloats("mode_logits", mode_logits, 2));
    if (out.arrays.back().values.size() != 2)
      throw py::value_error("mode_logits: expected 2 numbers [sparse, dense]");
  }
  if (!waypoint.is_none()) {
    out.arrays.push_back(CopyFloats("waypoint", waypoint, 8));
    if (out.arrays.back().values.size() < 7)
      throw py::value_error(
          "waypoint: expected 7 or 8 numbers [x, y, z, qx, qy, qz, qw(, gripper)]");
  }
  return out;
}

py::dict OutputDict(const Output& o) {
  py::dict d;
  for (const hydra::OutputArray& a : o.arrays)
    d[a.name.c_str()] = py::array_t<float>(std::vector<py::ssize_t>(a.shape.begin(), a.shape.end()),
                                           a.values.data());
  return d;
}

// ---- Policy ----

struct PyPolicy {
  std::unique_ptr<hydra::Policy> policy;
  std::mutex mutex;  // Step and Reset run without the GIL
};

hydra::PolicyOptions Options(int threads, bool reference_kernels, bool lock_memory,
                             int pin_first_cpu) {
  hydra::PolicyOptions options;
  options.threads = threads;
  options.reference_kernels = reference_kernels;
  options.lock_memory = lock_memory;
  options.pin_first_cpu = pin_first_cpu;
  return options;
}

std::unique_ptr<PyPolicy> LoadPolicy(const std::string& path, int threads, bool reference_kernels,
                                     bool lock_memory, int pin_first_cpu) {
  auto p = std::make_unique<PyPolicy>();
  hydra::Status s;
  {
    py::gil_scoped_release nogil;
    s = hydra::Policy::Load(path, Options(threads, reference_kernels, lock_memory, pin_first_cpu),
                            &p->policy);
  }
  ThrowIfError(s);
  return p;
}

std::unique_ptr<PyPolicy> PolicyFromBytes(const py::buffer& data, int threads,
                                          bool reference_kernels, bool lock_memory,
                                          int pin_first_cpu) {
  const py::buffer_info info = data.request();
  if (info.ndim != 1 || info.itemsize != 1 || info.strides[0] != 1)
    throw py::value_error("from_bytes: expected a contiguous bytes-like object");
  auto p = std::make_unique<PyPolicy>();
  hydra::Status s;
  {
    py::gil_scoped_release nogil;
    s = hydra::Policy::LoadFromMemory(
        info.ptr, static_cast<size_t>(info.size),
        Options(threads, reference_kernels, lock_memory, pin_first_cpu), &p->policy);
  }
  ThrowIfError(s);
  return p;
}

// The input `name`; ValueError naming the inputs when there is none.
const hydra::InputSpec& FindInput(const hydra::Policy& policy, const std::string& name) {
  const hydra::InputSpec* spec = nullptr;
  const hydra::Status s = policy.FindInput(name, &spec);
  if (!s.ok()) throw py::value_error(s.message());
  return *spec;
}

// Adds one numpy input to `map`. Views when the layout allows: a uint8
// frame whose pixels are packed (3 bytes each, rows any positive stride
// apart) and a C-contiguous float32 vector; anything else is converted once
// into an array kept in `keep`.
void AddInput(const hydra::InputSpec& spec, const py::handle& value, hydra::InputMap* map,
              std::vector<py::array>* keep) {
  const std::string& name = spec.name;
  if (spec.kind == hydra::InputSpec::Kind::kImage) {
    // A frame, or (frame, encoding) with encoding "rgb8", "bgr8", "rgba8", "bgra8", "mono8".
    py::handle frame = value;
    hydra::PixelEncoding encoding = hydra::PixelEncoding::kConfigured;
    if (py::isinstance<py::tuple>(value) && py::len(value) == 2) {
      const py::tuple pair = py::reinterpret_borrow<py::tuple>(value);
      frame = pair[0];
      ThrowIfError(hydra::ParsePixelEncoding(py::str(pair[1]).cast<std::string>(), &encoding));
    }
    const int channels = hydra::PixelEncodingChannels(encoding);
    py::array a = py::array::ensure(frame);
    if (!a || a.dtype().kind() != 'u' || a.itemsize() != 1) {
      throw py::value_error(
          "input '" + name + "': expected a uint8 frame" +
          (a ? ", got dtype " + py::str(a.dtype()).cast<std::string>() : std::string()));
    }
    if (a.ndim() == 2 && channels == 1) a = a.reshape({a.shape(0), a.shape(1), py::ssize_t{1}});
    if (a.ndim() != 3 || a.shape(2) != channels) {
      throw py::value_error("input '" + name + "': expected shape (height, width, " +
                            std::to_string(channels) + "), got " + ShapeOf(a));
    }
    if (a.strides(2) != 1 || a.strides(1) != channels || a.strides(0) < channels * a.shape(1)) {
      a = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
    }
    keep->push_back(a);
    hydra::ImageView view;
    view.data = static_cast<const uint8_t*>(a.data());
    view.height = static_cast<int>(a.shape(0));
    view.width = static_cast<int>(a.shape(1));
    view.channels = channels;
    view.row_stride = static_cast<size_t>(a.strides(0));
    view.encoding = encoding;
    map->SetImage(name, view);
    return;
  }
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a) throw py::value_error("input '" + name + "': expected an array of numbers");
  if (a.ndim() != 1) {
    throw py::value_error("input '" + name + "': expected shape (" + std::to_string(spec.shape[0]) +
                          ",), got " + ShapeOf(a));
  }
  keep->push_back(a);
  map->SetLowDim(name, a.data(), static_cast<int>(a.shape(0)));
}

// One step; with stage_times, (output, {stage name: seconds}).
py::object Step(PyPolicy& p, const py::dict& inputs, bool stage_times) {
  hydra::InputMap map;
  std::vector<py::array> keep;  // the arrays viewed, alive through the step
  for (const auto& item : inputs) {
    const std::string name = py::str(item.first);
    AddInput(FindInput(*p.policy, name), item.second, &map, &keep);
  }
  hydra::PolicyOutput out;
  hydra::StageTimes times;
  hydra::Status s;
  Output result;
  {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(p.mutex);
    s = p.policy->Step(map, &out, stage_times ? &times : nullptr);
    if (s.ok()) result = Output::From(out, *p.policy);
  }
  ThrowIfError(s);
  if (!stage_times) return py::cast(result);
  py::dict seconds;
  const std::vector<std::string>& names = p.policy->stage_names();
  for (size_t i = 0; i < names.size(); ++i) seconds[py::str(names[i])] = times.seconds[i];
  return py::make_tuple(result, seconds);
}

const char* KindName(hydra::InputSpec::Kind kind) {
  return kind == hydra::InputSpec::Kind::kImage ? "image" : "low_dim";
}

py::dict ConfigSummary(const hydra::Policy& policy) {
  const hydra::ModelConfig& c = policy.config();
  py::list cameras, low_dim;
  for (const hydra::CameraConfig& cam : c.cameras) {
    cameras.append(py::dict("name"_a = cam.name, "height"_a = cam.height, "width"_a = cam.width,
                            "crop_height"_a = cam.crop_height, "crop_width"_a = cam.crop_width));
  }
  for (const hydra::LowDimConfig& d : c.low_dim)
    low_dim.append(py::dict("name"_a = d.name, "dim"_a = d.dim));
  return py::dict(
      "cameras"_a = cameras, "low_dim"_a = low_dim, "action_dim"_a = c.action_dim,
      "action_head"_a = c.gmm ? "gmm" : "deterministic", "gmm_modes"_a = c.gmm ? c.gmm_modes : 0,
      "has_mode_head"_a = c.has_mode_head, "has_sparse_head"_a = c.has_sparse_head,
      "waypoint_dim"_a = c.has_sparse_head ? c.waypoint_dim() : 0, "lstm_layers"_a = c.lstm_layers,
      "lstm_hidden"_a = c.lstm_hidden, "reset_every"_a = c.reset_every,
      "arena_bytes"_a = policy.arena_bytes(), "weight_bytes"_a = policy.weight_bytes());
}

// ---- Scene, SegmentChecker ----

struct PyChecker {
  std::unique_ptr<hydra::SegmentChecker> checker;
};

py::dict CheckDict(const hydra::SegmentCheck& c) {
  return py::dict("verdict"_a = hydra::SegmentVerdictName(c.verdict), "safe"_a = c.safe(),
                  "piece"_a = c.piece, "time_of_contact"_a = c.time_of_contact,
                  "obstacle"_a = c.obstacle.empty() ? py::object(py::none()) : py::str(c.obstacle));
}

std::vector<std::string> PartNames(const std::vector<hydra::ScenePart>& parts) {
  std::vector<std::string> names;
  for (const hydra::ScenePart& p : parts) names.push_back(p.name);
  return names;
}

// ---- ModeMachine ----

struct PyModeMachine {
  hydra::ManualClock clock;  // set from each tick's time_s
  py::object checker;        // keeps the SegmentChecker alive
  std::unique_ptr<hydra::ModeMachine> machine;
};

// 'real_robot', 'sim', or a dict of WaypointControllerParams fields over the
// real robot's (max_pos_step, max_rot_step, pos_tolerance, rot_tolerance,
// normalized_output, pos_scale, rot_scale).
hydra::WaypointControllerParams ControllerParams(const py::object& controller) {
  hydra::WaypointControllerParams p = hydra::WaypointControllerParams::RealRobot();
  if (py::isinstance<py::str>(controller)) {
    const std::string name = controller.cast<std::string>();
    if (name == "sim") return hydra::WaypointControllerParams::Sim();
    if (name != "real_robot")
      throw py::value_error("controller: expected 'real_robot', 'sim' or a dict, got '" + name +
                            "'");
    return p;
  }
  if (!py::isinstance<py::dict>(controller))
    throw py::value_error("controller: expected 'real_robot', 'sim' or a dict");
  const std::pair<const char*, double*> numbers[] = {
      {"max_pos_step", &p.max_pos_step},   {"max_rot_step", &p.max_rot_step},
      {"pos_tolerance", &p.pos_tolerance}, {"rot_tolerance", &p.rot_tolerance},
      {"pos_scale", &p.pos_scale},         {"rot_scale", &p.rot_scale}};
  for (const auto& item : controller.cast<py::dict>()) {
    const std::string key = py::str(item.first);
    const auto* n = std::find_if(std::begin(numbers), std::end(numbers),
                                 [&](const auto& f) { return key == f.first; });
    if (n != std::end(numbers)) {
      *n->second = item.second.cast<double>();
    } else if (key == "normalized_output") {
      p.normalized_output = item.second.cast<bool>();
    } else {
      throw py::value_error("controller: unknown parameter '" + key + "'");
    }
  }
  return p;
}

// A mode machine's config from the keyword arguments ModeMachine and LiveLoop take.
hydra::ModeMachineConfig MachineConfig(double timeout_s, const py::object& controller,
                                       const std::string& mode_rule, double enter_sparse,
                                       double exit_sparse, const std::string& unsafe,
                                       bool recheck_while_following) {
  hydra::ModeMachineConfig c;
  c.timeout_s = timeout_s;
  c.controller = ControllerParams(controller);
  if (mode_rule == "hysteresis") {
    c.mode_rule.kind = hydra::ModeRuleConfig::Kind::kHysteresis;
  } else if (mode_rule != "argmax") {
    throw py::value_error("mode_rule: expected 'argmax' or 'hysteresis', got '" + mode_rule + "'");
  }
  c.mode_rule.enter_sparse = enter_sparse;
  c.mode_rule.exit_sparse = exit_sparse;
  if (unsafe == "shorten") {
    c.unsafe = hydra::UnsafePolicy::kShorten;
  } else if (unsafe != "reject") {
    throw py::value_error("unsafe: expected 'reject' or 'shorten', got '" + unsafe + "'");
  }
  c.recheck_while_following = recheck_while_following;
  return c;
}

std::unique_ptr<PyModeMachine> MakeModeMachine(double timeout_s, const py::object& controller,
                                               const py::object& checker,
                                               const std::string& mode_rule, double enter_sparse,
                                               double exit_sparse, const std::string& unsafe,
                                               bool recheck_while_following) {
  const hydra::ModeMachineConfig c = MachineConfig(timeout_s, controller, mode_rule, enter_sparse,
                                                   exit_sparse, unsafe, recheck_while_following);
  auto m = std::make_unique<PyModeMachine>();
  m->checker = checker;
  const hydra::SegmentChecker* raw =
      checker.is_none() ? nullptr : checker.cast<const PyChecker&>().checker.get();
  ThrowIfError(hydra::ModeMachine::Create(c, &m->clock, raw, &m->machine));
  return m;
}

// A tick's command and event: source, action, mode, latched, ..., segment_seconds.
py::dict TickDict(const hydra::TickResult& r) {
  const hydra::StepEvent& e = r.event;
  const bool has_waypoint = e.latched || e.release != hydra::ReleaseReason::kNone;
  return py::dict(
      "source"_a = hydra::CommandSourceName(r.command.source),
      "action"_a = py::array_t<double>(r.command.action_dim, r.command.action.data()),
      "mode"_a = e.mode, "latched"_a = e.latched, "latched_now"_a = e.latched_now,
      "shortened"_a = e.shortened,
      "waypoint"_a = has_waypoint ? py::object(FromPose(e.waypoint)) : py::object(py::none()),
      "release"_a = hydra::ReleaseReasonName(e.release),
      "rejection"_a = hydra::LatchRejectionName(e.rejection), "check"_a = CheckDict(e.check),
      "detail"_a = e.detail, "segment_ticks"_a = e.segment_ticks,
      "segment_seconds"_a = e.segment_seconds);
}

py::dict Tick(PyModeMachine& m, const Output& output, const py::object& current, double time_s) {
  const hydra::PolicyOutput policy = output.ToPolicyOutput();
  const hydra::Pose pose = ToPose(current, "current");
  hydra::TickResult r;
  hydra::Status s;
  {
    py::gil_scoped_release nogil;
    m.clock.Set(time_s);
    s = m.machine->Tick(policy, pose, &r);
  }
  ThrowIfError(s);
  return TickDict(r);
}

// ---- LiveLoop ----

// A ControlClock over a Python callable; a call that raises or returns a
// non-number reads as NaN (the loop then holds).
class PyClock : public hydra::ControlClock {
 public:
  explicit PyClock(py::object fn) : fn_(std::move(fn)) {}
  double Now() override {
    py::gil_scoped_acquire gil;
    try {
      return fn_().cast<double>();
    } catch (const std::exception&) {
      return std::numeric_limits<double>::quiet_NaN();
    }
  }

 private:
  py::object fn_;
};

// Every call locks `mutex` with the GIL released (the clock takes the GIL
// inside a tick, so waiting for the mutex with it held could deadlock).
struct PyLiveLoop {
  std::unique_ptr<PyClock> clock;  // null: the loop's SteadyClock
  std::unique_ptr<hydra::LiveLoop> loop;
  std::unique_ptr<hydra::EpisodeRecorder> recorder;  // while recording
  std::mutex mutex;

  template <typename Body>
  auto Locked(Body&& body) {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(mutex);
    return body(*loop);
  }
};

std::unique_ptr<PyLiveLoop> MakeLiveLoop(const std::string& path, const py::object& scene,
                                         double margin, int threads, double tick_seconds,
                                         double max_age_s, double max_skew_s, double deadline_s,
                                         const py::object& clock, double timeout_s,
                                         const py::object& controller, const std::string& mode_rule,
                                         double enter_sparse, double exit_sparse,
                                         const std::string& unsafe, bool recheck_while_following) {
  hydra::LiveLoopOptions options;
  options.machine = MachineConfig(timeout_s, controller, mode_rule, enter_sparse, exit_sparse,
                                  unsafe, recheck_while_following);
  options.tick_seconds = tick_seconds;
  options.max_age_s = max_age_s;
  options.max_skew_s = max_skew_s;
  options.deadline_s = deadline_s;
  auto l = std::make_unique<PyLiveLoop>();
  if (!clock.is_none()) {
    l->clock = std::make_unique<PyClock>(clock);
    options.clock = l->clock.get();
  }
  std::unique_ptr<hydra::SegmentChecker> checker;
  if (!scene.is_none())
    ThrowIfError(hydra::SegmentChecker::Create(scene.cast<const hydra::Scene&>(),
                                               hydra::SegmentCheckerOptions{margin}, &checker));
  std::unique_ptr<PyPolicy> policy = LoadPolicy(path, threads, false, false, -1);
  ThrowIfError(
      hydra::LiveLoop::Create(std::move(policy->policy), std::move(checker), options, &l->loop));
  return l;
}

void LiveSet(PyLiveLoop& l, const std::string& name, const py::handle& value, double stamp_s) {
  hydra::InputMap map;
  std::vector<py::array> keep;  // the converted array, alive through the copy
  AddInput(FindInput(l.loop->policy(), name), value, &map, &keep);
  ThrowIfError(l.Locked([&](hydra::LiveLoop& loop) {
    if (!map.images().empty()) return loop.SetImage(name, map.images()[0].view, stamp_s);
    const hydra::InputMap::LowDimEntry& e = map.low_dim()[0];
    return loop.SetLowDim(name, e.data, e.size, stamp_s);
  }));
}

py::dict LiveTickDict(PyLiveLoop& l) {
  hydra::LiveTick t;
  Output output;
  ThrowIfError(l.Locked([&](hydra::LiveLoop& loop) {
    loop.Tick(&t);
    if (t.hold == hydra::HoldReason::kNone) output = Output::From(t.output, loop.policy());
    return l.recorder ? l.recorder->Record(loop, t) : hydra::Status::Ok();
  }));
  py::dict d = TickDict(t.result);
  d["hold"] = hydra::HoldReasonName(t.hold);
  d["hold_detail"] = t.detail;
  d["tick"] = t.tick;
  d["start_s"] = t.start_s;
  d["elapsed_s"] = t.elapsed_s;
  d["output"] = t.hold == hydra::HoldReason::kNone ? py::cast(output) : py::object(py::none());
  return d;
}

py::dict CountersDict(const hydra::LiveCounters& c) {
  py::dict d("ticks"_a = c.ticks);
  for (int r = 0; r < hydra::kHoldReasons; ++r)
    d[hydra::HoldReasonName(static_cast<hydra::HoldReason>(r))] = c.by[r];
  return d;
}

// The Python log callback: leaked on purpose, so no Python object is
// destroyed after the interpreter is gone.
py::object* log_callback = new py::object();

void SetPyLogCallback(const py::object& callback) {
  *log_callback = callback;
  if (callback.is_none()) return hydra::SetLogCallback(nullptr, nullptr);
  hydra::SetLogCallback(
      [](hydra::LogLevel level, const char* message, void*) {
        py::gil_scoped_acquire gil;
        try {
          (*log_callback)(level == hydra::LogLevel::kWarning ? "warning" : "info", message);
        } catch (py::error_already_set& e) {
          e.discard_as_unraisable("hydra_rt log callback");
        }
      },
      nullptr);
}

// hydra_rt.InputSpec.
void BindInputSpec(py::module_& module) {
  py::class_<hydra::InputSpec>(module, "InputSpec",
                               "One input a policy reads, named as in its config.")
      .def_readonly("name", &hydra::InputSpec::name)
      .def_property_readonly(
          "kind", [](const hydra::InputSpec& s) { return KindName(s.kind); },
          "'image' (uint8 (H, W, 3)) or 'low_dim' (float (dim,))")
      .def_property_readonly("shape",
                             [](const hydra::InputSpec& s) { return py::tuple(py::cast(s.shape)); })
      .def_readonly("encoding", &hydra::InputSpec::encoding,
                    "images: what a bare (H, W, 3) frame is, 'rgb8' or 'bgr8'; '' for low-dim")
      .def_property_readonly(
          "crop",
          [](const hydra::InputSpec& s) { return py::make_tuple(s.crop_height, s.crop_width); },
          "images: the center crop (height, width) the network sees; (0, 0) for low-dim")
      .def("__repr__", [](const hydra::InputSpec& s) {
        return "InputSpec(" + py::repr(py::str(s.name)).cast<std::string>() + ", " +
               KindName(s.kind) + ", " +
               py::repr(py::tuple(py::cast(s.shape))).cast<std::string>() + ")";
      });
}

// hydra_rt.PolicyOutput.
void BindPolicyOutput(py::module_& module) {
  py::class_<Output>(module, "PolicyOutput", R"doc(
One policy step's prediction, the ModeMachine's input.

Arrays are float32 views of this object's storage (no copy; writing to them
changes the output): action (A,), mode_logits (2,) [sparse, dense] or None,
waypoint (7,) or (8,) [x, y, z, qx, qy, qz, qw(, gripper)] or None,
gmm_means (K, A) and gmm_logits (K,) for GMM heads or None.
PolicyOutput(action, mode_logits=None, waypoint=None) builds one by hand
(the numbers are copied).)doc")
      .def(py::init(&MakeOutput), "action"_a, "mode_logits"_a = py::none(),
           "waypoint"_a = py::none())
      .def_property_readonly("action", [](py::object self) { return OutputView(self, "action"); })
      .def_property_readonly("mode_logits",
                             [](py::object self) { return OutputView(self, "mode_logits"); })
      .def_property_readonly("waypoint",
                             [](py::object self) { return OutputView(self, "waypoint"); })
      .def_property_readonly("gmm_means",
                             [](py::object self) { return OutputView(self, "gmm_means"); })
      .def_property_readonly("gmm_logits",
                             [](py::object self) { return OutputView(self, "gmm_logits"); })
      .def_property_readonly(
          "mode", [](const Output& o) { return o.ToPolicyOutput().Mode(); },
          "0 sparse, 1 dense: argmax of mode_logits (1 without a mode head)")
      .def("as_dict", &OutputDict,
           "The outputs as copies, keyed like `hydra-rt run`'s npz: action, mode_logits, "
           "waypoint, gmm_means, gmm_logits (those the policy has).");
}

// hydra_rt.Policy.
void BindPolicy(py::module_& module) {
  py::class_<PyPolicy>(module, "Policy", R"doc(
A HYDRA policy loaded from a blob: Policy(path, threads=1, reference_kernels=False).

step(inputs) takes a dict {input name: numpy array} with every input in
`inputs`: uint8 frames (H, W, 3) at the camera's native size in the
input's `encoding`, or (frame, encoding) pairs ('rgb8', 'bgr8', (H, W, 3);
'rgba8', 'bgra8', (H, W, 4); 'mono8' is refused: models read colour), and
float low-dim vectors (dim,). Frames with packed pixels (any positive row stride,
e.g. a crop of a larger C-contiguous image) and C-contiguous float32 vectors
are read in place, without a copy; other layouts and dtypes (float64
low-dim, a non-contiguous frame) are converted once per call. Non-uint8
frames are refused. The GIL is released while the network runs.)doc")
      .def(py::init(&LoadPolicy), "path"_a, "threads"_a = 1, "reference_kernels"_a = false,
           "lock_memory"_a = false, "pin_first_cpu"_a = -1)
      .def_static("from_bytes", &PolicyFromBytes, "data"_a, "threads"_a = 1,
                  "reference_kernels"_a = false, "lock_memory"_a = false, "pin_first_cpu"_a = -1,
                  "Loads a blob held in memory (bytes, bytearray, a uint8 array); it is copied.")
      .def_property_readonly(
          "inputs", [](const PyPolicy& p) { return p.policy->inputs(); },
          "InputSpecs: cameras first, then low-dim inputs, each in config order.")
      .def("step", &Step, "inputs"_a, "stage_times"_a = false,
           "One control tick; returns a PolicyOutput, or with stage_times=True "
           "(PolicyOutput, {stage: seconds}) (stages as in `hydra-rt bench`).")
      .def_property_readonly(
          "metadata",
          [](const PyPolicy& p) {
            return py::module_::import("json").attr("loads")(p.policy->metadata());
          },
          "The blob: blob_version, bytes, checksum, config, metadata (accuracy table or None).")
      .def(
          "reset",
          [](PyPolicy& p) {
            py::gil_scoped_release nogil;
            std::lock_guard<std::mutex> lock(p.mutex);
            p.policy->Reset();
          },
          "Zeros the LSTM state and the tick counter (start of an episode).")
      .def_property_readonly(
          "tick",
          [](PyPolicy& p) {
            py::gil_scoped_release nogil;
            std::lock_guard<std::mutex> lock(p.mutex);
            return p.policy->tick();
          },
          "Steps since load or the last reset; the LSTM state resets every reset_every ticks.")
      .def_property_readonly(
          "config", [](const PyPolicy& p) { return ConfigSummary(*p.policy); },
          "A summary of the model config: cameras, low_dim, heads, LSTM, reset_every, sizes.");
}

// hydra_rt.Scene.
void BindScene(py::module_& module) {
  py::class_<hydra::Scene>(module, "Scene",
                           "Gripper, obstacles and workspace (schema: hydra/scene.h).")
      .def_static(
          "load",
          [](const std::string& path) {
            hydra::Scene scene;
            ThrowIfError(hydra::LoadSceneFile(path, &scene));
            return scene;
          },
          "path"_a)
      .def_static(
          "parse",
          [](const std::string& json) {
            hydra::Scene scene;
            ThrowIfError(hydra::ParseScene(json, &scene));
            return scene;
          },
          "json"_a)
      .def_property_readonly("gripper", [](const hydra::Scene& s) { return PartNames(s.gripper); })
      .def_property_readonly("obstacles",
                             [](const hydra::Scene& s) { return PartNames(s.obstacles); })
      .def_property_readonly(
          "workspace",
          [](const hydra::Scene& s) {
            return s.workspace ? py::object(py::make_tuple(s.workspace->min, s.workspace->max))
                               : py::object(py::none());
          },
          "(min, max) corners of the box bounding the controlled point, or None.");
}

// hydra_rt.SegmentChecker.
void BindSegmentChecker(py::module_& module) {
  py::class_<PyChecker>(module, "SegmentChecker", R"doc(
SegmentChecker(scene, margin=0.0): may the gripper sweep between two poses?

check(from_pose, to_pose) takes poses as 7 numbers [x, y, z, qx, qy, qz, qw]
and returns {"verdict", "safe", "piece", "time_of_contact", "obstacle"}.)doc")
      .def(py::init([](const hydra::Scene& scene, double margin) {
             auto c = std::make_unique<PyChecker>();
             ThrowIfError(hydra::SegmentChecker::Create(scene, hydra::SegmentCheckerOptions{margin},
                                                        &c->checker));
             return c;
           }),
           "scene"_a, "margin"_a = 0.0)
      .def(
          "check",
          [](const PyChecker& c, const py::object& from, const py::object& to) {
            const hydra::Pose a = ToPose(from, "from"), b = ToPose(to, "to");
            hydra::SegmentCheck check;
            hydra::Status s;
            {
              py::gil_scoped_release nogil;
              s = c.checker->CheckSegment(a, b, &check);
            }
            ThrowIfError(s);
            return CheckDict(check);
          },
          "from_pose"_a, "to_pose"_a);
}

// hydra_rt.ModeMachine.
void BindModeMachine(py::module_& module) {
  py::class_<PyModeMachine>(module, "ModeMachine", R"doc(
HYDRA's test-time execution (hydra/mode_machine.h), one tick per control tick.

ModeMachine(timeout_s=5.0, controller='real_robot' | 'sim', checker=None,
            mode_rule='argmax' | 'hysteresis', enter_sparse=0.6, exit_sparse=0.4,
            unsafe='reject' | 'shorten', recheck_while_following=True)
tick(output, current_pose, time_s) -> dict: source ('dense', 'waypoint'),
action (float64), mode, latched, latched_now, shortened, waypoint (7 numbers
or None), release, rejection, check, detail, segment_ticks, segment_seconds.
A bad pose, output or clock raises ValueError; the machine has then released
any waypoint, and the robot should hold.)doc")
      .def(py::init(&MakeModeMachine), "timeout_s"_a = 5.0, "controller"_a = "real_robot",
           "checker"_a = py::none(), "mode_rule"_a = "argmax", "enter_sparse"_a = 0.6,
           "exit_sparse"_a = 0.4, "unsafe"_a = "reject", "recheck_while_following"_a = true)
      .def("tick", &Tick, "output"_a, "current_pose"_a, "time_s"_a)
      .def("reset", [](PyModeMachine& m) { m.machine->Reset(); })
      .def_property_readonly("latched",
                             [](const PyModeMachine& m) { return m.machine->latched(); });
}

// hydra_rt.LiveLoop.
void BindLiveLoop(py::module_& module) {
  py::class_<PyLiveLoop>(module, "LiveLoop", R"doc(
The robot-side loop (hydra/live_loop.h): a policy, its mode machine and an
optional segment checker; observations kept with their stamps as they
arrive; one tick per control period.

LiveLoop(path, scene=None, margin=0.0, threads=1, tick_seconds=0.1,
         max_age_s=0.15, max_skew_s=0.1, deadline_s=0.08, clock=None,
         timeout_s=5.0, controller='real_robot', mode_rule='argmax',
         enter_sparse=0.6, exit_sparse=0.4, unsafe='reject',
         recheck_while_following=True)
clock: a callable returning seconds (default: a monotonic clock); stamps
must be in its time base. A clock that raises reads as NaN (the tick holds).
set(name, value, stamp_s) copies an input (the values Policy.step takes).
tick() -> the ModeMachine.tick dict plus hold ('none', 'stale', 'skewed',
'deadline_missed', 'invalid_input', 'unsafe'), hold_detail, tick (the
committed tick's index, -1 on hold), start_s, elapsed_s and output (the
PolicyOutput, None on hold). A hold's action is a zero delta with the last
command's gripper.)doc")
      .def(py::init(&MakeLiveLoop), "path"_a, "scene"_a = py::none(), "margin"_a = 0.0,
           "threads"_a = 1, "tick_seconds"_a = 0.1, "max_age_s"_a = 0.15, "max_skew_s"_a = 0.1,
           "deadline_s"_a = 0.08, "clock"_a = py::none(), "timeout_s"_a = 5.0,
           "controller"_a = "real_robot", "mode_rule"_a = "argmax", "enter_sparse"_a = 0.6,
           "exit_sparse"_a = 0.4, "unsafe"_a = "reject", "recheck_while_following"_a = true)
      .def("set", &LiveSet, "name"_a, "value"_a, "stamp_s"_a)
      .def("tick", &LiveTickDict)
      .def(
          "record",
          [](PyLiveLoop& l, const std::string& npz, const std::string& events) {
            ThrowIfError(l.Locked([&](hydra::LiveLoop& loop) {
              if (l.recorder)
                return hydra::Status(hydra::StatusCode::kFailedPrecondition, "already recording");
              return hydra::EpisodeRecorder::Open(npz, events, loop, &l.recorder);
            }));
          },
          "npz"_a, "events"_a,
          "Record every committed tick from now on (hydra/episode_recorder.h): obs/<input> "
          "arrays into `npz`, `hydra-rt run --events` lines into `events`.")
      .def(
          "stop_recording",
          [](PyLiveLoop& l) {
            ThrowIfError(l.Locked([&](hydra::LiveLoop&) {
              if (!l.recorder)
                return hydra::Status(hydra::StatusCode::kFailedPrecondition, "not recording");
              const hydra::Status s = l.recorder->Close();
              l.recorder.reset();
              return s;
            }));
          },
          "Finish the recording (writes the npz); returns nothing.")
      .def("reset",
           [](PyLiveLoop& l) {
             l.Locked([](hydra::LiveLoop& loop) {
               loop.Reset();
               return 0;
             });
           })
      .def_property_readonly("inputs",
                             [](const PyLiveLoop& l) { return l.loop->policy().inputs(); })
      .def_property_readonly(
          "counters",
          [](PyLiveLoop& l) {
            return CountersDict(l.Locked([](hydra::LiveLoop& loop) { return loop.counters(); }));
          },
          "{'ticks': n, 'none': committed, 'stale': n, 'skewed': n, ...}")
      .def_property_readonly("policy_tick", [](PyLiveLoop& l) {
        return l.Locked([](hydra::LiveLoop& loop) { return loop.policy().tick(); });
      });
}

}  // namespace

PYBIND11_MODULE(hydra_rt, module) {
  module.doc() = "hydra-rt: HYDRA policies, the mode machine and the FCL segment checker.";
  py::register_exception<HydraError>(module, "Error", PyExc_RuntimeError);
  module.attr("__version__") = hydra::Version();
  module.def("set_log_callback", &SetPyLogCallback, "callback"_a,
             "callback(level, message) for what the runtime reports (level 'info' or "
             "'warning'; at load: blob version, weight and arena bytes, threads, the kernels' CPU "
             "level); None stops it.");
  BindInputSpec(module);
  BindPolicyOutput(module);
  BindPolicy(module);
  BindScene(module);
  BindSegmentChecker(module);
  BindModeMachine(module);
  BindLiveLoop(module);
}
