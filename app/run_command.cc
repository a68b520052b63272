// hydra-rt run MODEL --observations OBS.npz [--out OUT.npz] [--events EVENTS.jsonl
//              [--scene SCENE.json] [--margin M] [--tick-seconds S] [--timeout S]]
//              [--reference-kernels]
//
// Steps the policy over every tick of a recorded episode (obs/<input> arrays:
// uint8 [T, H, W, 3] frames at native size, float [T, dim] low-dim) and writes
// per-tick outputs: action [T, A], mode_logits [T, 2] and waypoint [T, 7|8]
// (unnormalized) when the policy has those heads, gmm_means [T, K, A] and
// gmm_logits [T, K] for GMM heads. The LSTM state resets every reset_every
// ticks, as in training. Keys outside obs/ are ignored.
//
// --events replays the episode open loop: each tick's output goes through a
// ModeMachine (with a SegmentChecker on --scene) whose current pose is that
// tick's recorded end-effector pose (the policy's ee_position/ee_orientation
// or robot0_eef_pos/robot0_eef_quat inputs), and one JSON line per tick
// (io/event_json.h) is written.
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "hydra/control_clock.h"
#include "hydra/live_loop.h"
#include "hydra/mode_machine.h"
#include "hydra/policy.h"
#include "hydra/scene.h"
#include "hydra/segment_checker.h"
#include "io/event_json.h"
#include "io/npz.h"

namespace hydra::tools {
namespace {

struct Inputs {
  int ticks = -1;
  std::vector<const uint8_t*> frames;       // per camera: [T, H, W, 3]
  std::vector<std::vector<float>> low_dim;  // per input: [T, dim]
};

// Checks every input the policy needs; returns all problems, one per line.
std::string GatherInputs(const ModelConfig& c, const std::map<std::string, NpyArray>& npz,
                         Inputs* in) {
  std::string problems;
  auto ticks = [&](const std::string& key, int64_t t) {
    if (in->ticks < 0) in->ticks = static_cast<int>(t);
    if (t != in->ticks)
      problems += "  obs/" + key + " has " + std::to_string(t) + " ticks, other arrays have " +
                  std::to_string(in->ticks) + "\n";
  };
  for (const CameraConfig& cam : c.cameras) {
    const std::string want =
        "u1 [T, " + std::to_string(cam.height) + ", " + std::to_string(cam.width) + ", 3]";
    auto it = npz.find("obs/" + cam.name);
    if (it == npz.end()) {
      problems += "  missing obs/" + cam.name + " (" + want + ")\n";
      continue;
    }
    const NpyArray& a = it->second;
    if (a.dtype != "u1" || a.shape.size() != 4 || a.shape[1] != cam.height ||
        a.shape[2] != cam.width || a.shape[3] != 3) {
      problems += "  obs/" + cam.name + " is " + a.Describe() + ", expected " + want + "\n";
      continue;
    }
    ticks(cam.name, a.shape[0]);
    in->frames.push_back(a.data.data());
  }
  for (const LowDimConfig& d : c.low_dim) {
    const std::string want = "f4 or f8 [T, " + std::to_string(d.dim) + "]";
    auto it = npz.find("obs/" + d.name);
    if (it == npz.end()) {
      problems += "  missing obs/" + d.name + " (" + want + ")\n";
      continue;
    }
    const NpyArray& a = it->second;
    if (a.dtype == "u1" || a.shape.size() != 2 || a.shape[1] != d.dim) {
      problems += "  obs/" + d.name + " is " + a.Describe() + ", expected " + want + "\n";
      continue;
    }
    ticks(d.name, a.shape[0]);
    std::vector<float> v(static_cast<size_t>(a.numel()));
    for (size_t i = 0; i < v.size(); ++i) {
      if (a.dtype == "f4") {
        std::memcpy(&v[i], &a.data[4 * i], 4);
      } else {
        double x;
        std::memcpy(&x, &a.data[8 * i], 8);
        v[i] = static_cast<float>(x);
      }
    }
    in->low_dim.push_back(std::move(v));
  }
  if (problems.empty() && in->ticks <= 0) problems = "  no ticks\n";
  return problems;
}

struct RunArgs {
  std::string model, observations, out, scene, events;
  double margin = 0.0, tick_seconds = 0.1, timeout_seconds = 5.0;
  PolicyOptions options;
};

// Drives the mode machine (with the scene's checker when there is one) and
// writes one event line per tick to a file.
class EventLog {
 public:
  Status Open(const RunArgs& args, const ModelConfig& c) {
    Status s = FindPoseInputs(c, &position_, &orientation_);
    if (!s.ok())
      return Status(s.code(), "--events needs the end-effector pose, but " + s.message());
    if (!args.scene.empty()) {
      Scene scene;
      s = LoadSceneFile(args.scene, &scene);
      if (s.ok()) s = SegmentChecker::Create(scene, SegmentCheckerOptions{args.margin}, &checker_);
      if (!s.ok()) return s;
    }
    ModeMachineConfig config;
    config.timeout_s = args.timeout_seconds;
    s = ModeMachine::Create(config, &clock_, checker_.get(), &machine_);
    if (!s.ok()) return s;
    file_.reset(std::fopen(args.events.c_str(), "w"));
    if (!file_) return Status(StatusCode::kIoError, "cannot write " + args.events);
    path_ = args.events;
    tick_seconds_ = args.tick_seconds;
    return s;
  }

  bool enabled() const { return file_ != nullptr; }

  Status Tick(int tick, const Observation& obs, const PolicyOutput& out) {
    Pose eef;
    for (int i = 0; i < 3; ++i) eef.position[i] = obs.low_dim[position_][i];
    for (int i = 0; i < 4; ++i) eef.quat_xyzw[i] = obs.low_dim[orientation_][i];
    TickResult r;
    const Status s = machine_->Tick(out, eef, &r);
    if (!s.ok()) return s;
    clock_.Advance(tick_seconds_);
    if (std::fprintf(file_.get(), "%s\n", TickEventJson(tick, eef, r).c_str()) < 0)
      return Status(StatusCode::kIoError, "cannot write " + path_);
    return s;
  }

  Status Close() {
    return std::fclose(file_.release()) == 0
               ? Status::Ok()
               : Status(StatusCode::kIoError, "cannot write " + path_);
  }

 private:
  struct FileCloser {
    void operator()(FILE* f) const { std::fclose(f); }
  };
  int position_ = -1, orientation_ = -1;
  std::unique_ptr<SegmentChecker> checker_;
  ManualClock clock_;
  std::unique_ptr<ModeMachine> machine_;
  std::unique_ptr<FILE, FileCloser> file_;
  std::string path_;
  double tick_seconds_ = 0.1;
};

int Fail(const char* what, const Status& s) {
  std::fprintf(stderr, "run: %s%s\n", what, s.message().c_str());
  return 2;
}

int Run(const RunArgs& args) {
  const std::string& model = args.model;
  const std::string& observations = args.observations;
  std::unique_ptr<Policy> policy;
  Status s = Policy::Load(model, args.options, &policy);
  if (!s.ok()) return Fail("", s);
  const ModelConfig& c = policy->config();
  std::map<std::string, NpyArray> npz;
  s = ReadNpz(observations, "obs/", &npz);
  if (!s.ok()) return Fail("", s);
  Inputs in;
  const std::string problems = GatherInputs(c, npz, &in);
  if (!problems.empty()) {
    std::fprintf(stderr, "run: %s does not fit %s:\n%s", observations.c_str(), model.c_str(),
                 problems.c_str());
    return 2;
  }
  EventLog events;
  if (!args.events.empty()) {
    s = events.Open(args, c);
    if (!s.ok()) return Fail("", s);
  }
  const size_t T = static_cast<size_t>(in.ticks);
  const std::vector<OutputArray> layout = policy->OutputArrays();
  std::vector<std::vector<float>> series(layout.size());  // per output, T rows
  Observation obs;
  PolicyOutput out;
  for (size_t t = 0; t < T; ++t) {
    for (size_t i = 0; i < c.cameras.size(); ++i) {
      const CameraConfig& cam = c.cameras[i];
      obs.images[i] =
          ImageView{in.frames[i] + t * cam.height * cam.width * 3, cam.height, cam.width, 3, 0};
    }
    for (size_t i = 0; i < c.low_dim.size(); ++i) {
      obs.low_dim[i] = in.low_dim[i].data() + t * c.low_dim[i].dim;
      obs.low_dim_size[i] = c.low_dim[i].dim;
    }
    s = policy->Step(obs, &out);
    if (s.ok() && events.enabled()) s = events.Tick(static_cast<int>(t), obs, out);
    if (!s.ok()) return Fail(("tick " + std::to_string(t) + ": ").c_str(), s);
    const std::vector<OutputArray> arrays = policy->OutputArrays(&out);
    for (size_t k = 0; k < arrays.size(); ++k)
      series[k].insert(series[k].end(), arrays[k].values.begin(), arrays[k].values.end());
  }
  if (events.enabled()) {
    s = events.Close();
    if (!s.ok()) return Fail("", s);
    std::printf("wrote %s: %d tick events%s\n", args.events.c_str(), in.ticks,
                args.scene.empty() ? " (no scene: no segment checks)" : "");
  }
  if (args.out.empty()) return 0;
  const int64_t t64 = in.ticks;
  std::vector<NpzEntry> entries;
  for (size_t k = 0; k < layout.size(); ++k) {
    NpzEntry e{layout[k].name, {t64}, &series[k]};
    e.shape.insert(e.shape.end(), layout[k].shape.begin(), layout[k].shape.end());
    entries.push_back(std::move(e));
  }
  s = WriteNpz(args.out, entries);
  if (!s.ok()) return Fail("", s);
  std::string names;
  for (const NpzEntry& e : entries) names += (names.empty() ? "" : ", ") + e.key;
  std::printf("wrote %s: %d ticks (%s), hidden state reset every %d ticks\n", args.out.c_str(),
              in.ticks, names.c_str(), c.reset_every);
  return 0;
}

}  // namespace

void AddRunCommand(CLI::App* app, int* exit_code) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app->add_subcommand(
      "run", "per-tick outputs of a recorded episode; with --events, its mode-machine replay");
  cmd->add_option("MODEL", args->model, "policy blob (.hblob)")->required();
  cmd->add_option("--observations", args->observations,
                  "episode .npz (np.savez) of obs/<input> arrays [T, ...]; other keys are ignored")
      ->required();
  CLI::Option* out = cmd->add_option("--out", args->out,
                                     "write action, mode_logits, waypoint (and GMM) [T, ...] here");
  CLI::Option* events = cmd->add_option(
      "--events", args->events,
      "replay the outputs through the mode machine, current pose from the episode's "
      "end-effector inputs; write one JSON event per tick (JSON lines) here");
  cmd->add_option("--scene", args->scene, "scene JSON: check waypoint segments against it")
      ->needs(events);
  cmd->add_option("--margin", args->margin, "segment checker safety margin (m)")
      ->capture_default_str()
      ->check(FiniteNumber(0.0))
      ->needs(events);
  cmd->add_option("--tick-seconds", args->tick_seconds, "control clock seconds per tick")
      ->capture_default_str()
      ->check(FiniteNumber(1e-6))
      ->needs(events);
  cmd->add_option("--timeout", args->timeout_seconds,
                  "release a latched waypoint after this many control seconds")
      ->capture_default_str()
      ->check(FiniteNumber(1e-6))
      ->needs(events);
  cmd->add_flag("--reference-kernels", args->options.reference_kernels,
                "run the plain-loop reference kernels instead of the fast ones");
  cmd->callback([args, exit_code, out, events] {
    if (out->count() + events->count() == 0) throw CLI::RequiredError("--out or --events");
    *exit_code = Run(*args);
  });
  cmd->footer(
      "Event lines: tick, policy_mode, executed, latched, latched_now, shortened, waypoint, "
      "release, rejection {reason, verdict, obstacle, time_of_contact}, detail, segment_ticks, "
      "segment_seconds, command, eef (see io/event_json.h).\n"
      "Exit codes: 0 success, 2 bad input or usage (every missing or mis-shaped array is named).");
}

}  // namespace hydra::tools
