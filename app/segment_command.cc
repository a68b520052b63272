// hydra-rt segment SCENE.json --from x y z qx qy qz qw --to x y z qx qy qz qw [--margin M]
// Checks one straight-line + geodesic segment of the scene's gripper against
// the scene and prints one JSON object:
//   {"collides": bool, "time_of_contact": t, "obstacle": name or null, "verdict": v}
// collides is true for every unsafe verdict (collision, starts_in_contact,
// outside_workspace); time_of_contact is the first violation's fraction of
// the segment, 1 and a null obstacle when free. Exit 0 when the check ran,
// 2 on bad input (message on stderr), 1 when FCL could not check.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "hydra/scene.h"
#include "hydra/segment_checker.h"
#include "io/event_json.h"

namespace hydra::tools {
namespace {

struct SegmentArgs {
  std::string scene;
  std::vector<double> from, to;
  double margin = 0.0;
};

int BadInput(const std::string& message) {
  std::fprintf(stderr, "hydra-rt segment: %s\n", message.c_str());
  return 2;
}

int Segment(const SegmentArgs& args) {
  if (args.scene.empty()) return BadInput("missing SCENE.json");
  Pose from{{args.from[0], args.from[1], args.from[2]},
            {args.from[3], args.from[4], args.from[5], args.from[6]}};
  Pose to{{args.to[0], args.to[1], args.to[2]}, {args.to[3], args.to[4], args.to[5], args.to[6]}};
  Status s = ValidatePose(from, "--from");
  if (s.ok()) s = ValidatePose(to, "--to");
  if (!s.ok()) return BadInput(s.message());
  Scene scene;
  s = LoadSceneFile(args.scene, &scene);
  if (!s.ok()) return BadInput(s.message());
  std::unique_ptr<SegmentChecker> checker;
  s = SegmentChecker::Create(scene, SegmentCheckerOptions{args.margin}, &checker);
  if (!s.ok()) return BadInput(s.message());
  SegmentCheck check;
  s = checker->CheckSegment(from, to, &check);
  if (!s.ok()) {
    std::fprintf(stderr, "hydra-rt segment: %s\n", s.message().c_str());
    return s.code() == StatusCode::kInvalidArgument ? 2 : 1;
  }
  const std::string obstacle = check.obstacle.empty() ? "null" : JsonString(check.obstacle);
  std::printf(
      "{\"collides\": %s, \"time_of_contact\": %.9g, \"obstacle\": %s, \"verdict\": \"%s\"}\n",
      check.safe() ? "false" : "true", check.time_of_contact, obstacle.c_str(),
      SegmentVerdictName(check.verdict));
  return 0;
}

}  // namespace

void AddSegmentCommand(CLI::App* app, int* exit_code) {
  auto args = std::make_shared<SegmentArgs>();
  CLI::App* cmd = app->add_subcommand(
      "segment", "check one gripper segment against a scene; prints one JSON object");
  // Not ->required(): CLI11 would then leave a pose's last number to SCENE.
  cmd->add_option("SCENE", args->scene, "scene JSON, required (see the README's scene schema)");
  for (auto [flag, pose] : {std::pair{"--from", &args->from}, std::pair{"--to", &args->to}})
    cmd->add_option(flag, *pose, std::string(flag + 2) + " pose: x y z (m) qx qy qz qw")
        ->required()
        ->expected(7)
        ->allow_extra_args(false)
        ->check(FiniteNumber(-HUGE_VAL));
  cmd->add_option("--margin", args->margin, "safety margin inflating the gripper (m)")
      ->capture_default_str()
      ->check(FiniteNumber(0.0));
  cmd->footer(
      "Prints {\"collides\": bool, \"time_of_contact\": t, \"obstacle\": name or null, "
      "\"verdict\": free|collision|starts_in_contact|outside_workspace}.\n"
      "Exit codes: 0 the check ran (whatever the verdict), 1 FCL could not check, 2 bad input "
      "or usage.");
  cmd->callback([args, exit_code] { *exit_code = Segment(*args); });
}

}  // namespace hydra::tools
