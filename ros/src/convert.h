// Message <-> hydra conversions for the ROS node (ros/src/node.cc), kept free
// of any ROS header: the functions take a message's fields, so a ROS 2 node
// (sensor_msgs::msg::Image has the same fields) calls the same code.
//
// The mapping (ros/README.md):
//   sensor_msgs/Image   -> ImageView viewing msg.data: height, width, step (the
//                          row stride), encoding rgb8 | bgr8 | rgba8 | bgra8 |
//                          mono8 (the live loop reorders the channels to the
//                          model's; it refuses mono8 by name)
//   geometry_msgs/PoseStamped -> ee position [x, y, z], orientation [x, y, z, w]
//                          (float32, as the policy reads them)
//   sensor_msgs/JointState    -> a low-dim input: position[] as float32
//   Command (action_dim A)    -> linear = action[0..2], angular = action[3..5],
//                          gripper = action[6..A-1]
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hydra/live_loop.h"
#include "hydra/observation.h"
#include "hydra/status.h"
#include "hydra/waypoint_controller.h"

namespace hydra_ros {

// A sensor_msgs/Image's fields.
struct ImageFields {
  std::string_view encoding;
  uint32_t height = 0, width = 0, step = 0;
  const uint8_t* data = nullptr;
  size_t size = 0;  // bytes in data
};

template <class ImageMsg>
ImageFields FieldsOf(const ImageMsg& m) {
  return ImageFields{m.encoding, m.height, m.width, m.step, m.data.data(), m.data.size()};
}

// Ok: *frame views in.data (valid while the message lives). kInvalidArgument
// naming the problem: an encoding the runtime does not know, a zero size, a
// step shorter than a row, data shorter than height * step.
hydra::Status FrameFromImage(const ImageFields& in, hydra::ImageView* frame);

// A pose's doubles as the policy's float32 inputs (no checks: the live loop
// holds on a non-finite or non-unit pose).
void PoseToInputs(double px, double py, double pz, double qx, double qy, double qz, double qw,
                  float position[3], float quat_xyzw[4]);

// JointState position[] (or any doubles) as float32.
void DoublesToFloats(const std::vector<double>& in, std::vector<float>* out);

struct CommandFields {
  double linear[3] = {0, 0, 0};   // action[0..2]: dpos xyz
  double angular[3] = {0, 0, 0};  // action[3..5]: drot roll pitch yaw
  std::vector<double> gripper;    // action[6..action_dim-1]
};
// A command of action_dim 0 (the mode machine's own hold) is all zeros and
// no gripper values.
void SplitCommand(const hydra::Command& command, CommandFields* out);

// "%.9g" of v: the text `hydra-rt run --events` writes.
std::string Number(double v);

// One tick as a diagnostic_msgs/DiagnosticStatus's level, message and
// key/value pairs: level 0 (OK) committed, 1 (WARN) hold, 2 (ERROR) unsafe;
// message "<source>" or "hold: <reason>: <detail>"; values tick, hold,
// hold_detail, source, policy_mode, latched, latched_now, release,
// rejection, segment_ticks, start_s, elapsed_s, command (space separated),
// input_errors and the counters (count_ticks, count_none, count_stale, ...).
struct TickStatus {
  uint8_t level = 0;
  std::string message;
  std::vector<std::pair<std::string, std::string>> values;
};
TickStatus DescribeTick(const hydra::LiveTick& tick, const hydra::LiveCounters& counters,
                        const std::string& input_errors);

// Sets a WaypointControllerParams field by its name (max_pos_step,
// max_rot_step, pos_tolerance, rot_tolerance, pos_scale, rot_scale;
// normalized_output takes 0/1); kInvalidArgument for another name.
hydra::Status SetControllerParam(const std::string& name, double value,
                                 hydra::WaypointControllerParams* params);
extern const char* const kControllerParams[7];

}  // namespace hydra_ros
