// hydra-rt segment SCENE.json --from x y z qx qy qz qw --to x y z qx qy qz qw [--margin M]
// Checks one straight-line + geodesic segment of the scene's gripper against
// the scene and prints one JSON object:
//   {"collides": bool, "time_of_contact": t, "obstacle": name or null, "verdict": v}
// collides is true for every unsafe verdict (collision, starts_in_contact,
// outside_workspace); time_of_contact is the first violation's fraction of
// the segment, 1 and a null obstacle when free. Exit 0 when the check ran,
// 2 on bad input (message on stderr), 1 when FCL could not check.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "hydra/scene.h"
#include "hydra/segment_checker.h"
#include "tools/commands.h"

namespace hydra::tools {
namespace {

constexpr char kUsage[] =
    "usage: hydra-rt segment SCENE.json --from x y z qx qy qz qw --to x y z qx qy qz qw "
    "[--margin M]\n";

int BadInput(const std::string& message) {
  std::fprintf(stderr, "hydra-rt segment: %s\n%s", message.c_str(), kUsage);
  return 2;
}

bool ParseNumber(const char* text, double* out) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

// The 7 numbers after argv[*i] (the flag) as a pose; *i ends on the last one.
bool ParsePose(int argc, char** argv, int* i, Pose* pose, std::string* error) {
  const char* flag = argv[*i];
  double v[7];
  for (int k = 0; k < 7; ++k) {
    if (*i + 1 >= argc) {
      *error = std::string(flag) + " needs 7 numbers: x y z qx qy qz qw";
      return false;
    }
    const char* text = argv[++*i];
    if (!ParseNumber(text, &v[k])) {
      *error = std::string(flag) + ": '" + text + "' is not a finite number";
      return false;
    }
  }
  *pose = Pose{{v[0], v[1], v[2]}, {v[3], v[4], v[5], v[6]}};
  const Status s = ValidatePose(*pose, flag);
  if (!s.ok()) *error = s.message();
  return s.ok();
}

std::string JsonString(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

int SegmentCommand(int argc, char** argv) {
  std::string scene_path;
  std::optional<Pose> from, to;
  double margin = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    std::string error;
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (arg == "--from" || arg == "--to") {
      Pose pose;
      if (!ParsePose(argc, argv, &i, &pose, &error)) return BadInput(error);
      (arg == "--from" ? from : to) = pose;
    } else if (arg == "--margin") {
      if (i + 1 >= argc || !ParseNumber(argv[i + 1], &margin) || margin < 0.0) {
        return BadInput("--margin needs a finite number >= 0 (metres)");
      }
      ++i;
    } else if (!arg.empty() && arg[0] == '-') {
      return BadInput("unknown option " + arg);
    } else if (scene_path.empty()) {
      scene_path = arg;
    } else {
      return BadInput("unexpected argument " + arg);
    }
  }
  if (scene_path.empty()) return BadInput("missing SCENE.json");
  if (!from || !to) return BadInput(!from ? "missing --from" : "missing --to");

  Scene scene;
  Status s = LoadSceneFile(scene_path, &scene);
  if (!s.ok()) return BadInput(s.message());
  std::unique_ptr<SegmentChecker> checker;
  s = SegmentChecker::Create(scene, SegmentCheckerOptions{margin}, &checker);
  if (!s.ok()) return BadInput(s.message());
  SegmentCheck check;
  s = checker->CheckSegment(*from, *to, &check);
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

}  // namespace hydra::tools
