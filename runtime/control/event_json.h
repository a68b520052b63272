// JSON text written by hydra-rt: quoted strings, and the one-line object
// `hydra-rt run --events` writes per tick (read back by `hydra-rt plot`):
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

#include "hydra/mode_machine.h"
#include "hydra/pose.h"

namespace hydra {

// `s` as a JSON string literal, quotes and control characters escaped.
std::string JsonString(std::string_view s);

// One tick's event line (no trailing newline); "object" only when given.
std::string TickEventJson(int tick, const Pose& eef, const TickResult& result,
                          const std::array<double, 3>* object = nullptr);

}  // namespace hydra
