// consumer MODEL SCENE: uses only the installed public headers. Loads a
// policy, steps it on named inputs, ticks a mode machine with a segment
// checker over the scene, and checks a segment that must collide. Exit 0
// when everything behaves, 1 otherwise (the failure printed).
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "hydra/control_clock.h"
#include "hydra/mode_machine.h"
#include "hydra/policy.h"
#include "hydra/scene.h"
#include "hydra/segment_checker.h"

namespace {

int Fail(const char* what, const hydra::Status& s) {
  std::fprintf(stderr, "consumer: %s: %s\n", what, s.message().c_str());
  return 1;
}

hydra::Pose At(double x, double y, double z) {
  hydra::Pose p;
  p.position = {x, y, z};
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer MODEL SCENE\n");
    return 2;
  }
  std::unique_ptr<hydra::Policy> policy;
  hydra::Status s = hydra::Policy::Load(argv[1], {}, &policy);
  if (!s.ok()) return Fail("load", s);

  // Synthetic inputs of the shapes the policy asks for, by name.
  std::vector<std::vector<uint8_t>> frames;
  std::vector<std::vector<float>> low_dim;
  hydra::InputMap inputs;
  for (const hydra::InputSpec& spec : policy->inputs()) {
    if (spec.kind == hydra::InputSpec::Kind::kImage) {
      frames.emplace_back(static_cast<size_t>(spec.shape[0]) * spec.shape[1] * spec.shape[2]);
      for (size_t i = 0; i < frames.back().size(); ++i) frames.back()[i] = i * 7 % 251;
      hydra::ImageView v;
      v.data = frames.back().data();
      v.height = spec.shape[0];
      v.width = spec.shape[1];
      inputs.SetImage(spec.name, v);
    } else {
      low_dim.emplace_back(spec.shape[0], 0.1f);
      inputs.SetLowDim(spec.name, low_dim.back().data(), spec.shape[0]);
    }
    std::printf("input %s [%d%s]\n", spec.name.c_str(), spec.shape[0],
                spec.shape.size() > 1 ? ", ..." : "");
  }

  hydra::Scene scene;
  s = hydra::LoadSceneFile(argv[2], &scene);
  if (!s.ok()) return Fail("scene", s);
  std::unique_ptr<hydra::SegmentChecker> checker;
  s = hydra::SegmentChecker::Create(scene, {}, &checker);
  if (!s.ok()) return Fail("checker", s);
  hydra::ManualClock clock;
  std::unique_ptr<hydra::ModeMachine> machine;
  s = hydra::ModeMachine::Create({}, &clock, checker.get(), &machine);
  if (!s.ok()) return Fail("mode machine", s);

  for (int t = 0; t < 3; ++t) {
    hydra::PolicyOutput out;
    s = policy->Step(inputs, &out);
    if (!s.ok()) return Fail("step", s);
    if (out.action_dim != policy->config().action_dim) {
      std::fprintf(stderr, "consumer: action_dim %d, config says %d\n", out.action_dim,
                   policy->config().action_dim);
      return 1;
    }
    for (int i = 0; i < out.action_dim; ++i)
      if (!std::isfinite(out.action[i])) {
        std::fprintf(stderr, "consumer: action[%d] is not finite\n", i);
        return 1;
      }
    hydra::TickResult r;
    s = machine->Tick(out, At(0.3, 0.3, 0.4), &r);
    if (!s.ok()) return Fail("tick", s);
    std::printf("tick %d: mode %d, command %s, action[0] %.6f\n", t, r.event.mode,
                hydra::CommandSourceName(r.command.source), out.action[0]);
    clock.Advance(0.1);
  }

  hydra::SegmentCheck check;
  s = checker->CheckSegment(At(-0.3, 0.0, 0.12), At(0.3, 0.0, 0.12), &check);
  if (!s.ok()) return Fail("segment", s);
  std::printf("segment through the scene: %s %s\n", hydra::SegmentVerdictName(check.verdict),
              check.obstacle.c_str());
  if (check.safe()) {
    std::fprintf(stderr, "consumer: a segment through the obstacles was called free\n");
    return 1;
  }
  std::printf("consumer: ok\n");
  return 0;
}
