// JSON text written by hydra-rt: quoted strings, and the one-line object
// `hydra-rt run --events` writes per tick (read back by ReadEventLines, for
// `hydra-rt plot`):
//   {"tick": t, "policy_mode": "sparse"|"dense", "executed": "dense"|"waypoint"|"hold",
//                                         the command's source
//    "latched": bool, "latched_now": bool, "shortened": bool,
//    "waypoint": POSE or null,            the latched waypoint (also on its release tick)
//    "release": null or "reached"|"timeout"|"unsafe"|"invalid_input",
//    "rejection": null or {"reason": r, "verdict": v, "obstacle": name or null,
//                          "time_of_contact": t},
//    "detail": text or null,              why, for invalid waypoints and failed checks
//    "segment_ticks": n, "segment_seconds": s,
//    "command": [...],                    the action sent ([] on hold)
//    "eef": POSE,                         the end-effector pose the tick used
//    "object": [x, y, z]}                 optional: the manipulated object's position
//   POSE: {"position": [x, y, z], "quat_xyzw": [x, y, z, w]}
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "hydra/mode_machine.h"
#include "hydra/pose.h"
#include "hydra/status.h"

namespace hydra {

// `s` as a JSON string literal, quotes and control characters escaped.
std::string JsonString(std::string_view s);

// One tick's event line (no trailing newline); "object" only when given.
std::string TickEventJson(int tick, const Pose& eef, const TickResult& result,
                          const std::array<double, 3>* object = nullptr);

// What `hydra-rt plot` reads of one event line.
struct EventLine {
  int tick = 0;
  bool policy_sparse = false;
  std::string executed;  // dense, waypoint, hold
  bool latched_now = false;
  std::string release;  // empty: none
  bool rejected = false;
  bool has_waypoint = false;
  bool has_object = false;  // a closed-loop episode's object position
  std::array<double, 3> waypoint{}, eef{}, object{};
};

// The event lines of a file (blank lines skipped); ticks must count up and
// there must be at least one. Errors name the file and line.
Status ReadEventLines(const std::string& path, std::vector<EventLine>* events);

}  // namespace hydra
