#include "convert.h"

#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "hydra/mode_machine.h"
#include "hydra/policy_output.h"

namespace hydra_ros {

using hydra::Status;
using hydra::StatusCode;

Status FrameFromImage(const ImageFields& in, hydra::ImageView* frame) {
  hydra::PixelEncoding encoding;
  Status s = hydra::ParsePixelEncoding(in.encoding, &encoding);
  if (!s.ok()) return Status(StatusCode::kInvalidArgument, "image encoding: " + s.message());
  if (encoding == hydra::PixelEncoding::kConfigured)  // "configured" is no ROS encoding
    return Status(StatusCode::kInvalidArgument,
                  "image encoding 'configured': expected rgb8, bgr8, rgba8, bgra8 or mono8");
  const int channels = hydra::PixelEncodingChannels(encoding);
  if (in.height == 0 || in.width == 0)
    return Status(StatusCode::kInvalidArgument,
                  "empty image " + std::to_string(in.height) + "x" + std::to_string(in.width));
  const uint64_t row = static_cast<uint64_t>(in.width) * static_cast<uint64_t>(channels);
  if (in.step < row)
    return Status(StatusCode::kInvalidArgument, "image step " + std::to_string(in.step) +
                                                    " is shorter than a row of " +
                                                    std::to_string(row) + " bytes");
  const uint64_t need = static_cast<uint64_t>(in.height) * in.step;
  if (in.data == nullptr || in.size < need)
    return Status(StatusCode::kInvalidArgument, "image data has " + std::to_string(in.size) +
                                                    " bytes, height * step is " +
                                                    std::to_string(need));
  if (in.height > INT32_MAX || in.width > INT32_MAX)
    return Status(StatusCode::kInvalidArgument, "image too large");
  frame->data = in.data;
  frame->height = static_cast<int>(in.height);
  frame->width = static_cast<int>(in.width);
  frame->channels = channels;
  frame->row_stride = in.step;
  frame->encoding = encoding;
  return Status::Ok();
}

void PoseToInputs(double px, double py, double pz, double qx, double qy, double qz, double qw,
                  float position[3], float quat_xyzw[4]) {
  position[0] = static_cast<float>(px);
  position[1] = static_cast<float>(py);
  position[2] = static_cast<float>(pz);
  quat_xyzw[0] = static_cast<float>(qx);
  quat_xyzw[1] = static_cast<float>(qy);
  quat_xyzw[2] = static_cast<float>(qz);
  quat_xyzw[3] = static_cast<float>(qw);
}

void DoublesToFloats(const std::vector<double>& in, std::vector<float>* out) {
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) (*out)[i] = static_cast<float>(in[i]);
}

void SplitCommand(const hydra::Command& command, CommandFields* out) {
  const int dim = command.action_dim;
  for (int i = 0; i < 3; ++i) {
    out->linear[i] = i < dim ? command.action[i] : 0.0;
    out->angular[i] = 3 + i < dim ? command.action[3 + i] : 0.0;
  }
  out->gripper.clear();
  for (int i = 6; i < dim; ++i) out->gripper.push_back(command.action[i]);
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

namespace {

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

const char* Bool(bool b) { return b ? "true" : "false"; }

}  // namespace

TickStatus DescribeTick(const hydra::LiveTick& tick, const hydra::LiveCounters& counters,
                        const std::string& input_errors) {
  TickStatus st;
  const bool held = tick.hold != hydra::HoldReason::kNone;
  const hydra::StepEvent& e = tick.result.event;
  const char* source = hydra::CommandSourceName(tick.result.command.source);
  st.level = !held ? 0 : tick.hold == hydra::HoldReason::kUnsafe ? 2 : 1;
  st.message = held ? std::string("hold: ") + hydra::HoldReasonName(tick.hold) + ": " + tick.detail
                    : std::string(source);
  std::string command;
  for (int i = 0; i < tick.result.command.action_dim; ++i)
    command += (i ? " " : "") + Number(tick.result.command.action[i]);
  auto add = [&st](const char* key, std::string value) {
    st.values.emplace_back(key, std::move(value));
  };
  add("tick", std::to_string(tick.tick));
  add("hold", hydra::HoldReasonName(tick.hold));
  add("hold_detail", tick.detail);
  add("source", source);
  add("policy_mode", held ? "none" : e.mode == hydra::kModeSparse ? "sparse" : "dense");
  add("latched", Bool(e.latched));
  add("latched_now", Bool(e.latched_now));
  add("release", held ? "none" : hydra::ReleaseReasonName(e.release));
  add("rejection", held ? "none" : hydra::LatchRejectionName(e.rejection));
  add("segment_ticks", std::to_string(e.segment_ticks));
  add("start_s", Exact(tick.start_s));
  add("elapsed_s", Exact(tick.elapsed_s));
  add("command", command);
  add("input_errors", input_errors);
  add("count_ticks", std::to_string(counters.ticks));
  for (int r = 0; r < hydra::kHoldReasons; ++r)
    st.values.emplace_back(
        std::string("count_") + hydra::HoldReasonName(static_cast<hydra::HoldReason>(r)),
        std::to_string(counters.by[static_cast<size_t>(r)]));
  return st;
}

const char* const kControllerParams[7] = {"max_pos_step",     "max_rot_step", "pos_tolerance",
                                          "rot_tolerance",    "pos_scale",    "rot_scale",
                                          "normalized_output"};

Status SetControllerParam(const std::string& name, double value,
                          hydra::WaypointControllerParams* p) {
  if (name == "max_pos_step") {
    p->max_pos_step = value;
  } else if (name == "max_rot_step") {
    p->max_rot_step = value;
  } else if (name == "pos_tolerance") {
    p->pos_tolerance = value;
  } else if (name == "rot_tolerance") {
    p->rot_tolerance = value;
  } else if (name == "pos_scale") {
    p->pos_scale = value;
  } else if (name == "rot_scale") {
    p->rot_scale = value;
  } else if (name == "normalized_output") {
    p->normalized_output = value != 0.0;
  } else {
    return Status(StatusCode::kInvalidArgument, "unknown controller parameter '" + name + "'");
  }
  return Status::Ok();
}

}  // namespace hydra_ros
