#include "io/event_json.h"

#include <cmath>
#include <cstdio>

#include "util/json.h"
#include "util/regular_file.h"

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

constexpr uint64_t kMaxEventsBytes = uint64_t{1} << 30;

Status Bad(const std::string& where, const std::string& what) {
  return Status(StatusCode::kInvalidArgument, where + ": " + what);
}

// [x, y, z] of finite numbers.
Status ReadPoint(const json::Value* p, const std::string& where, std::array<double, 3>* out) {
  if (!p || !p->is_array() || p->items().size() != 3) return Bad(where, "needs [x, y, z]");
  double v[3];
  for (int i = 0; i < 3; ++i) {
    const json::Value& c = p->items()[i];
    if (!c.is_number() || !std::isfinite(c.as_number()))
      return Bad(where, "position holds a non-number");
    v[i] = c.as_number();
  }
  *out = {v[0], v[1], v[2]};
  return Status::Ok();
}

Status ReadPosition(const json::Value* pose, const std::string& where, std::array<double, 3>* out) {
  const json::Value* p = pose && pose->is_object() ? pose->Find("position") : nullptr;
  if (!p) return Bad(where, "needs {\"position\": [x, y, z], ...}");
  return ReadPoint(p, where + ": \"position\"", out);
}

Status ParseEvent(const std::string& text, const std::string& where, EventLine* e) {
  json::Value v;
  Status s = json::Parse(text, &v);
  if (!s.ok()) return Bad(where, s.message());
  if (!v.is_object()) return Bad(where, "not a JSON object");
  const json::Value* tick = v.Find("tick");
  const json::Value* mode = v.Find("policy_mode");
  const json::Value* executed = v.Find("executed");
  const json::Value* latched_now = v.Find("latched_now");
  const json::Value* release = v.Find("release");
  const json::Value* rejection = v.Find("rejection");
  const json::Value* waypoint = v.Find("waypoint");
  if (!tick || !json::IsIntegerIn(*tick, 0, 1e9))
    return Bad(where, "\"tick\" must be an integer >= 0");
  if (!mode || !mode->is_string() ||
      (mode->as_string() != "sparse" && mode->as_string() != "dense"))
    return Bad(where, "\"policy_mode\" must be \"sparse\" or \"dense\"");
  if (!executed || !executed->is_string()) return Bad(where, "\"executed\" must be a string");
  if (!latched_now || !latched_now->is_bool()) return Bad(where, "\"latched_now\" must be a bool");
  if (!release || !(release->is_null() || release->is_string()))
    return Bad(where, "\"release\" must be null or a string");
  if (!rejection || !(rejection->is_null() || rejection->is_object()))
    return Bad(where, "\"rejection\" must be null or an object");
  if (!waypoint) return Bad(where, "missing \"waypoint\"");
  e->tick = static_cast<int>(tick->as_number());
  e->policy_sparse = mode->as_string() == "sparse";
  e->executed = executed->as_string();
  e->latched_now = latched_now->as_bool();
  e->release = release->is_null() ? "" : release->as_string();
  e->rejected = rejection->is_object();
  e->has_waypoint = !waypoint->is_null();
  if (e->has_waypoint) {
    s = ReadPosition(waypoint, where + ": \"waypoint\"", &e->waypoint);
    if (!s.ok()) return s;
  }
  const json::Value* object = v.Find("object");
  e->has_object = object != nullptr;
  if (object) {
    s = ReadPoint(object, where + ": \"object\"", &e->object);
    if (!s.ok()) return s;
  }
  return ReadPosition(v.Find("eef"), where + ": \"eef\"", &e->eef);
}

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

Status ReadEventLines(const std::string& path, std::vector<EventLine>* events) {
  std::vector<uint8_t> bytes;
  Status s = ReadRegularFile(path, kMaxEventsBytes, &bytes);
  if (!s.ok()) return s;
  const std::string text(bytes.begin(), bytes.end());
  size_t line = 0;
  for (size_t at = 0; at < text.size();) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    ++line;
    if (end > at) {
      EventLine e;
      s = ParseEvent(text.substr(at, end - at), path + ":" + std::to_string(line), &e);
      if (!s.ok()) return s;
      if (!events->empty() && e.tick <= events->back().tick)
        return Bad(path + ":" + std::to_string(line), "ticks must count up");
      events->push_back(e);
    }
    at = end + 1;
  }
  if (events->empty()) return Bad(path, "no events");
  return Status::Ok();
}

}  // namespace hydra
