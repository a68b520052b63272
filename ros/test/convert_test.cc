// ros/src/convert.cc without ROS: image fields to frames (and their refusals),
// the command's split into twist + gripper, the tick's diagnostic values and
// the controller parameters. Run by scripts/ros_test.sh.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "convert.h"

namespace {

int failures = 0;

#define CHECK(cond)                                                          \
  do {                                                                       \
    if (!(cond)) {                                                           \
      std::fprintf(stderr, "%s:%d: CHECK(%s)\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                            \
    }                                                                        \
  } while (0)

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string Value(const hydra_ros::TickStatus& st, const std::string& key) {
  for (const auto& kv : st.values)
    if (kv.first == key) return kv.second;
  return "<missing " + key + ">";
}

void Frames() {
  std::vector<uint8_t> data(4 * 10 * 2, 7);  // 2 rows of 4 bgra8 pixels, step 10 (padded)
  hydra_ros::ImageFields in{"bgra8", 2, 4, 20, data.data(), 40};
  hydra::ImageView f;
  CHECK(hydra_ros::FrameFromImage(in, &f).ok());
  CHECK(f.data == data.data() && f.height == 2 && f.width == 4 && f.channels == 4);
  CHECK(f.row_stride == 20 && f.encoding == hydra::PixelEncoding::kBgra8);

  in.encoding = "mono8";  // known to the runtime (which refuses it for colour models)
  CHECK(hydra_ros::FrameFromImage(in, &f).ok() && f.channels == 1);

  hydra_ros::ImageFields bad = in;
  bad.encoding = "yuv422";
  hydra::Status s = hydra_ros::FrameFromImage(bad, &f);
  CHECK(!s.ok() && Contains(s.message(), "yuv422"));
  bad.encoding = "configured";
  CHECK(!hydra_ros::FrameFromImage(bad, &f).ok());
  bad = in;
  bad.encoding = "rgb8";
  bad.step = 11;  // a row of 4 rgb8 pixels is 12 bytes
  s = hydra_ros::FrameFromImage(bad, &f);
  CHECK(!s.ok() && Contains(s.message(), "shorter than a row of 12 bytes"));
  bad = in;
  bad.size = 39;
  s = hydra_ros::FrameFromImage(bad, &f);
  CHECK(!s.ok() && Contains(s.message(), "39 bytes, height * step is 40"));
  bad = in;
  bad.height = 0;
  CHECK(!hydra_ros::FrameFromImage(bad, &f).ok());
  bad = in;
  bad.data = nullptr;
  CHECK(!hydra_ros::FrameFromImage(bad, &f).ok());
}

void PoseAndCommand() {
  float pos[3], quat[4];
  hydra_ros::PoseToInputs(0.5, -0.25, NAN, 0, 0, 0, 1, pos, quat);
  CHECK(pos[0] == 0.5f && pos[1] == -0.25f && std::isnan(pos[2]) && quat[3] == 1.0f);
  std::vector<float> floats;
  hydra_ros::DoublesToFloats({0.125, 3.0}, &floats);
  CHECK(floats.size() == 2 && floats[0] == 0.125f && floats[1] == 3.0f);

  hydra::Command c;
  c.source = hydra::CommandSource::kDense;
  c.action_dim = 8;
  for (int i = 0; i < 8; ++i) c.action[static_cast<size_t>(i)] = 0.5 + i;
  hydra_ros::CommandFields out;
  hydra_ros::SplitCommand(c, &out);
  CHECK(out.linear[0] == 0.5 && out.linear[2] == 2.5 && out.angular[0] == 3.5 &&
        out.angular[2] == 5.5);
  CHECK(out.gripper == std::vector<double>({6.5, 7.5}));
  c.action_dim = 0;  // the mode machine's own hold
  hydra_ros::SplitCommand(c, &out);
  CHECK(out.linear[0] == 0.0 && out.angular[2] == 0.0 && out.gripper.empty());
  CHECK(hydra_ros::Number(0.1f) == "0.100000001");
}

void Diagnostics() {
  hydra::LiveTick tick;
  tick.hold = hydra::HoldReason::kStale;
  tick.detail = "input 'image' is 0.3 s old (max_age_s 0.15 s)";
  tick.result.command.action_dim = 7;
  tick.result.command.action[6] = 0.25;
  hydra::LiveCounters counters;
  counters.ticks = 5;
  counters.by[static_cast<size_t>(hydra::HoldReason::kNone)] = 4;
  counters.by[static_cast<size_t>(hydra::HoldReason::kStale)] = 1;
  hydra_ros::TickStatus st = hydra_ros::DescribeTick(tick, counters, "image: bad");
  CHECK(st.level == 1);
  CHECK(st.message == "hold: stale: input 'image' is 0.3 s old (max_age_s 0.15 s)");
  CHECK(Value(st, "hold") == "stale" && Value(st, "source") == "hold");
  CHECK(Value(st, "tick") == "-1" && Value(st, "policy_mode") == "none");
  CHECK(Value(st, "command") == "0 0 0 0 0 0 0.25");
  CHECK(Value(st, "input_errors") == "image: bad");
  CHECK(Value(st, "count_ticks") == "5" && Value(st, "count_none") == "4" &&
        Value(st, "count_stale") == "1" && Value(st, "count_unsafe") == "0");

  tick.hold = hydra::HoldReason::kUnsafe;
  CHECK(hydra_ros::DescribeTick(tick, counters, "").level == 2);

  tick.hold = hydra::HoldReason::kNone;
  tick.detail.clear();
  tick.tick = 3;
  tick.result.command.source = hydra::CommandSource::kWaypoint;
  tick.result.event.mode = hydra::kModeSparse;
  tick.result.event.latched = true;
  st = hydra_ros::DescribeTick(tick, counters, "");
  CHECK(st.level == 0 && st.message == "waypoint");
  CHECK(Value(st, "tick") == "3" && Value(st, "policy_mode") == "sparse" &&
        Value(st, "latched") == "true" && Value(st, "release") == "none");
}

void Controller() {
  hydra::WaypointControllerParams p;
  for (const char* name : hydra_ros::kControllerParams)
    CHECK(hydra_ros::SetControllerParam(name, 1.0, &p).ok());
  CHECK(p.max_pos_step == 1.0 && p.rot_scale == 1.0 && p.normalized_output);
  CHECK(hydra_ros::SetControllerParam("normalized_output", 0.0, &p).ok() && !p.normalized_output);
  CHECK(!hydra_ros::SetControllerParam("max_speed", 1.0, &p).ok());
}

}  // namespace

int main() {
  Frames();
  PoseAndCommand();
  Diagnostics();
  Controller();
  if (failures) {
    std::fprintf(stderr, "convert_test: %d failures\n", failures);
    return 1;
  }
  std::printf("convert_test: ok\n");
  return 0;
}
