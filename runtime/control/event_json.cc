#include "control/event_json.h"

#include <cstdio>

namespace hydra {
namespace {

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

template <typename Values>
std::string Array(const Values& values, size_t n) {
  std::string s = "[";
  for (size_t i = 0; i < n; ++i) s += (i ? ", " : "") + Number(values[i]);
  return s + "]";
}

std::string PoseJson(const Pose& p) {
  return "{\"position\": " + Array(p.position, 3) + ", \"quat_xyzw\": " + Array(p.quat_xyzw, 4) +
         "}";
}

const char* Bool(bool b) { return b ? "true" : "false"; }

}  // namespace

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

std::string TickEventJson(int tick, const Pose& eef, const TickResult& result,
                          const std::array<double, 3>* object) {
  const StepEvent& e = result.event;
  const bool has_waypoint = e.latched || e.release != ReleaseReason::kNone;
  std::string rejection = "null";
  if (e.rejection != LatchRejection::kNone) {
    rejection = std::string("{\"reason\": \"") + LatchRejectionName(e.rejection) +
                "\", \"verdict\": \"" + SegmentVerdictName(e.check.verdict) + "\", \"obstacle\": " +
                (e.check.obstacle.empty() ? "null" : JsonString(e.check.obstacle)) +
                ", \"time_of_contact\": " + Number(e.check.time_of_contact) + "}";
  }
  return "{\"tick\": " + std::to_string(tick) + ", \"policy_mode\": \"" +
         (e.mode == kModeSparse ? "sparse" : "dense") + "\", \"executed\": \"" +
         CommandSourceName(result.command.source) + "\", \"latched\": " + Bool(e.latched) +
         ", \"latched_now\": " + Bool(e.latched_now) + ", \"shortened\": " + Bool(e.shortened) +
         ", \"waypoint\": " + (has_waypoint ? PoseJson(e.waypoint) : "null") + ", \"release\": " +
         (e.release == ReleaseReason::kNone
              ? std::string("null")
              : std::string("\"") + ReleaseReasonName(e.release) + "\"") +
         ", \"rejection\": " + rejection +
         ", \"detail\": " + (e.detail.empty() ? "null" : JsonString(e.detail)) +
         ", \"segment_ticks\": " + std::to_string(e.segment_ticks) +
         ", \"segment_seconds\": " + Number(e.segment_seconds) + ", \"command\": " +
         Array(result.command.action, static_cast<size_t>(result.command.action_dim)) +
         ", \"eef\": " + PoseJson(eef) +
         (object ? ", \"object\": " + Array(*object, 3) : std::string()) + "}";
}

}  // namespace hydra
