// hydra_rt_node: a ROS 1 node on hydra::LiveLoop (include/hydra/live_loop.h).
// Subscribes one sensor_msgs/Image per camera input (topic = the input's
// name), the end-effector pose (geometry_msgs/PoseStamped on ee_pose) and
// every other low-dim input (sensor_msgs/JointState, topic = the input's
// name, e.g. gripper_pos), each with its header stamp as the observation
// time; publishes each tick's command (command/twist, command/gripper) and
// event (diagnostics). ros/README.md lists the parameters and the mapping;
// the conversions are in convert.cc (no ROS there).
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>

#include "convert.h"
#include "hydra/live_loop.h"
#include "hydra/policy.h"
#include "hydra/scene.h"
#include "hydra/segment_checker.h"

namespace hydra_ros {
namespace {

// timer mode: ROS time (the header stamps' time base), never decreasing.
class RosClock : public hydra::ControlClock {
 public:
  double Now() override {
    last_ = std::max(last_, ros::Time::now().toSec());
    return last_;
  }

 private:
  double last_ = 0.0;
};

// complete_set mode: the newest stamp received, so ages and skews depend on
// the stamps alone and a tick takes no clock time (no deadline miss).
class StampClock : public hydra::ControlClock {
 public:
  double Now() override { return newest_; }
  void Saw(double stamp) {
    if (std::isfinite(stamp)) newest_ = std::max(newest_, stamp);
  }

 private:
  double newest_ = 0.0;
};

class Node {
 public:
  bool Init(ros::NodeHandle& nh, ros::NodeHandle& pnh);

 private:
  void OnImage(const std::string& name, const sensor_msgs::ImageConstPtr& msg);
  void OnPose(const geometry_msgs::PoseStampedConstPtr& msg);
  void OnLowDim(const std::string& name, const sensor_msgs::JointStateConstPtr& msg);
  void Received(const std::string& name, double stamp, const hydra::Status& s);
  void Tick();

  std::unique_ptr<hydra::LiveLoop> loop_;
  RosClock ros_clock_;
  StampClock stamp_clock_;
  bool complete_set_ = false;
  std::string frame_id_;
  std::string position_name_, orientation_name_;
  std::map<std::string, bool> fresh_;         // complete_set: received since the last tick
  std::map<std::string, std::string> error_;  // the last message's conversion error, per input
  std::vector<float> floats_;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher twist_pub_, gripper_pub_, diag_pub_;
  ros::Timer timer_;
  std::string hardware_id_;
};

template <class T>
T Param(ros::NodeHandle& pnh, const std::string& name, T fallback) {
  T value;
  pnh.param<T>(name, value, fallback);
  return value;
}

bool Node::Init(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const std::string blob = Param<std::string>(pnh, "blob", "");
  if (blob.empty()) {
    ROS_FATAL("hydra_rt_node: set ~blob (the model's .hblob)");
    return false;
  }
  hydra::PolicyOptions popt;
  popt.threads = Param<int>(pnh, "threads", 1);
  popt.pin_first_cpu = Param<int>(pnh, "pin_cpu", -1);
  popt.lock_memory = Param<bool>(pnh, "lock_memory", false);
  std::unique_ptr<hydra::Policy> policy;
  hydra::Status s = hydra::Policy::Load(blob, popt, &policy);
  if (!s.ok()) {
    ROS_FATAL("hydra_rt_node: %s", s.message().c_str());
    return false;
  }
  if (popt.pin_first_cpu >= CPU_SETSIZE) {
    ROS_FATAL("hydra_rt_node: ~pin_cpu %d is not a CPU", popt.pin_first_cpu);
    return false;
  }
  if (popt.pin_first_cpu >= 0) {  // the loop runs on this (the spinning) thread
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(popt.pin_first_cpu, &set);
    if (pthread_setaffinity_np(pthread_self(), sizeof set, &set) != 0)
      ROS_WARN("hydra_rt_node: cannot pin the node's thread to CPU %d", popt.pin_first_cpu);
  }
  std::unique_ptr<hydra::SegmentChecker> checker;
  const std::string scene_path = Param<std::string>(pnh, "scene", "");
  if (!scene_path.empty()) {
    hydra::Scene scene;
    s = hydra::LoadSceneFile(scene_path, &scene);
    if (s.ok())
      s = hydra::SegmentChecker::Create(
          scene, hydra::SegmentCheckerOptions{Param<double>(pnh, "margin", 0.0)}, &checker);
    if (!s.ok()) {
      ROS_FATAL("hydra_rt_node: %s", s.message().c_str());
      return false;
    }
  }
  hydra::LiveLoopOptions lopt;
  const std::string controller = Param<std::string>(pnh, "controller", "real_robot");
  if (controller == "sim") {
    lopt.machine.controller = hydra::WaypointControllerParams::Sim();
  } else if (controller != "real_robot") {
    ROS_FATAL("hydra_rt_node: ~controller is 'real_robot' or 'sim', not '%s'", controller.c_str());
    return false;
  }
  for (const char* name : kControllerParams) {
    double v;
    if (pnh.getParam(std::string("controller_params/") + name, v))
      SetControllerParam(name, v, &lopt.machine.controller);
  }
  lopt.machine.timeout_s = Param<double>(pnh, "timeout", 5.0);
  const double rate = Param<double>(pnh, "rate", 10.0);
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    ROS_FATAL("hydra_rt_node: ~rate must be > 0");
    return false;
  }
  lopt.tick_seconds = 1.0 / rate;
  lopt.max_age_s = Param<double>(pnh, "max_age", lopt.max_age_s);
  lopt.max_skew_s = Param<double>(pnh, "max_skew", lopt.max_skew_s);
  lopt.deadline_s = Param<double>(pnh, "deadline", lopt.deadline_s);
  const std::string tick_on = Param<std::string>(pnh, "tick_on", "timer");
  if (tick_on != "timer" && tick_on != "complete_set") {
    ROS_FATAL("hydra_rt_node: ~tick_on is 'timer' or 'complete_set', not '%s'", tick_on.c_str());
    return false;
  }
  complete_set_ = tick_on == "complete_set";
  lopt.clock = complete_set_ ? static_cast<hydra::ControlClock*>(&stamp_clock_) : &ros_clock_;
  frame_id_ = Param<std::string>(pnh, "frame_id", "");
  hardware_id_ = blob;

  const hydra::ModelConfig config = policy->config();  // a copy: the policy moves
  int position = -1, orientation = -1;
  s = hydra::FindPoseInputs(config, &position, &orientation);
  if (s.ok()) s = hydra::LiveLoop::Create(std::move(policy), std::move(checker), lopt, &loop_);
  if (!s.ok()) {
    ROS_FATAL("hydra_rt_node: %s", s.message().c_str());
    return false;
  }
  position_name_ = config.low_dim[static_cast<size_t>(position)].name;
  orientation_name_ = config.low_dim[static_cast<size_t>(orientation)].name;

  const int queue = complete_set_ ? 100 : 1;  // timer mode: the latest message only
  for (const hydra::CameraConfig& cam : config.cameras) {
    const std::string name = cam.name;
    fresh_[name] = false;
    subs_.push_back(nh.subscribe<sensor_msgs::Image>(
        name, queue,
        boost::function<void(const sensor_msgs::ImageConstPtr&)>(
            [this, name](const sensor_msgs::ImageConstPtr& m) { OnImage(name, m); })));
  }
  fresh_["ee_pose"] = false;
  subs_.push_back(nh.subscribe("ee_pose", queue, &Node::OnPose, this));
  for (size_t i = 0; i < config.low_dim.size(); ++i) {
    if (static_cast<int>(i) == position || static_cast<int>(i) == orientation) continue;
    const std::string name = config.low_dim[i].name;
    fresh_[name] = false;
    subs_.push_back(nh.subscribe<sensor_msgs::JointState>(
        name, queue,
        boost::function<void(const sensor_msgs::JointStateConstPtr&)>(
            [this, name](const sensor_msgs::JointStateConstPtr& m) { OnLowDim(name, m); })));
  }
  twist_pub_ = nh.advertise<geometry_msgs::TwistStamped>("command/twist", 10);
  gripper_pub_ = nh.advertise<sensor_msgs::JointState>("command/gripper", 10);
  diag_pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("diagnostics", 10);
  if (!complete_set_)
    timer_ = nh.createTimer(ros::Duration(1.0 / rate), [this](const ros::TimerEvent&) { Tick(); });
  std::string topics;
  for (const auto& f : fresh_) topics += " " + f.first;
  ROS_INFO("hydra_rt_node: %s, inputs:%s; ticking %s", blob.c_str(), topics.c_str(),
           complete_set_ ? "once per complete observation set" : "on a timer");
  return true;
}

void Node::Received(const std::string& name, double stamp, const hydra::Status& s) {
  if (s.ok()) {
    error_.erase(name);
  } else {
    error_[name] = s.message();
    ROS_WARN_THROTTLE(1.0, "hydra_rt_node: %s: %s", name.c_str(), s.message().c_str());
  }
  if (!complete_set_) return;
  stamp_clock_.Saw(stamp);
  fresh_[name] = true;
  for (const auto& f : fresh_)
    if (!f.second) return;
  Tick();
}

void Node::OnImage(const std::string& name, const sensor_msgs::ImageConstPtr& msg) {
  const double stamp = msg->header.stamp.toSec();
  hydra::ImageView frame;
  hydra::Status s = FrameFromImage(FieldsOf(*msg), &frame);
  // A message that is no frame: the slot holds an error (null data), so the
  // ticks hold (invalid_input) until a good frame arrives.
  const hydra::Status set = loop_->SetImage(name, s.ok() ? frame : hydra::ImageView{}, stamp);
  Received(name, stamp, s.ok() ? set : s);
}

void Node::OnPose(const geometry_msgs::PoseStampedConstPtr& msg) {
  const double stamp = msg->header.stamp.toSec();
  const geometry_msgs::Pose& p = msg->pose;
  float pos[3], quat[4];
  PoseToInputs(p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y,
               p.orientation.z, p.orientation.w, pos, quat);
  hydra::Status s = loop_->SetLowDim(position_name_, pos, 3, stamp);
  const hydra::Status q = loop_->SetLowDim(orientation_name_, quat, 4, stamp);
  Received("ee_pose", stamp, s.ok() ? q : s);
}

void Node::OnLowDim(const std::string& name, const sensor_msgs::JointStateConstPtr& msg) {
  const double stamp = msg->header.stamp.toSec();
  DoublesToFloats(msg->position, &floats_);
  const hydra::Status s =
      loop_->SetLowDim(name, floats_.data(), static_cast<int>(floats_.size()), stamp);
  Received(name, stamp, s);
}

void Node::Tick() {
  for (auto& f : fresh_) f.second = false;
  hydra::LiveTick tick;
  loop_->Tick(&tick);
  const ros::Time stamp(std::max(0.0, tick.start_s));

  CommandFields cmd;
  SplitCommand(tick.result.command, &cmd);
  geometry_msgs::TwistStamped twist;
  twist.header.stamp = stamp;
  twist.header.frame_id = frame_id_;
  twist.twist.linear.x = cmd.linear[0];
  twist.twist.linear.y = cmd.linear[1];
  twist.twist.linear.z = cmd.linear[2];
  twist.twist.angular.x = cmd.angular[0];
  twist.twist.angular.y = cmd.angular[1];
  twist.twist.angular.z = cmd.angular[2];
  sensor_msgs::JointState gripper;
  gripper.header.stamp = stamp;
  gripper.header.frame_id = frame_id_;
  for (size_t i = 0; i < cmd.gripper.size(); ++i)
    gripper.name.push_back(cmd.gripper.size() == 1 ? "gripper" : "gripper_" + std::to_string(i));
  gripper.position = cmd.gripper;

  std::string errors;
  for (const auto& e : error_) errors += (errors.empty() ? "" : "; ") + e.first + ": " + e.second;
  const TickStatus st = DescribeTick(tick, loop_->counters(), errors);
  diagnostic_msgs::DiagnosticArray diag;
  diag.header.stamp = stamp;
  diagnostic_msgs::DiagnosticStatus status;
  status.level = st.level;
  status.name = "hydra_rt: live loop";
  status.message = st.message;
  status.hardware_id = hardware_id_;
  for (const auto& kv : st.values) {
    diagnostic_msgs::KeyValue v;
    v.key = kv.first;
    v.value = kv.second;
    status.values.push_back(v);
  }
  diag.status.push_back(status);

  twist_pub_.publish(twist);
  gripper_pub_.publish(gripper);
  diag_pub_.publish(diag);
}

}  // namespace
}  // namespace hydra_ros

int main(int argc, char** argv) {
  ros::init(argc, argv, "hydra_rt_node");
  ros::NodeHandle nh, pnh("~");
  hydra_ros::Node node;
  if (!node.Init(nh, pnh)) return 1;
  ros::spin();
  return 0;
}
