#include "sim/gripper_env.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "control/quaternion.h"

namespace hydra::sim {
namespace {

constexpr const char* kDimNames[kActionDim] = {"dpos x",     "dpos y",   "dpos z", "drot roll",
                                               "drot pitch", "drot yaw", "gripper"};
constexpr double kFingerHalf[3] = {0.01, 0.006, 0.025};  // pad half sizes (x, y, z)
constexpr double kFingerZ = -0.02;                       // pad centre: spans z -0.045 .. +0.005
constexpr int kSettleSteps = 50;                         // physics steps after placement
// The table: its top is z = 0. The physics and the scene use this one box.
const BoxGeom kTable{"table", {0.5, 0.65, 0.025}, {0.5, 0.0, -0.025}};

std::string Fmt(const char* format, double a, double b, double c) {
  char text[128];
  std::snprintf(text, sizeof text, format, a, b, c);
  return text;
}

// MuJoCo wxyz <-> xyzw.
std::array<double, 4> ToXyzw(const mjtNum* wxyz) { return {wxyz[1], wxyz[2], wxyz[3], wxyz[0]}; }
void FromXyzw(const std::array<double, 4>& q, mjtNum* wxyz) {
  wxyz[0] = q[3];
  wxyz[1] = q[0];
  wxyz[2] = q[1];
  wxyz[3] = q[2];
}

std::array<double, 4> DownQuat(double yaw) {
  return {std::cos(0.5 * yaw), std::sin(0.5 * yaw), 0.0, 0.0};
}

// MuJoCo's warnings (an unstable step, say) go to stderr, not to a
// MUJOCO_LOG.TXT in the working directory.
void WarnOnStderr(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

// The warnings after which MuJoCo resets the state (mj_checkPos / Vel / Acc:
// a NaN or a value beyond mjMAXVAL). mj_resetData clears the counters and
// those checks count their warning again after their own reset, so a
// non-zero count since our Reset is an instability.
constexpr struct {
  mjtWarning warning;
  const char* name;
} kStateResets[] = {{mjWARN_BADQPOS, "mjWARN_BADQPOS (bad qpos)"},
                    {mjWARN_BADQVEL, "mjWARN_BADQVEL (bad qvel)"},
                    {mjWARN_BADQACC, "mjWARN_BADQACC (bad qacc)"}};

}  // namespace

void PlaceGripperStart(Rng* rng, Placement* p) {
  p->gripper_position = {rng->Uniform(0.4, 0.6), rng->Uniform(-0.1, 0.1), rng->Uniform(0.22, 0.32)};
  p->gripper_yaw = rng->Uniform(-0.5, 0.5);
}

std::vector<BoxGeom> GripperBoxes(double finger_opening) {
  const double y = finger_opening + kFingerHalf[1];
  const std::array<double, 3> pad{kFingerHalf[0], kFingerHalf[1], kFingerHalf[2]};
  return {{"palm", {0.015, 0.06, 0.01}, {0.0, 0.0, -0.055}},
          {"finger_left", pad, {0.0, y, kFingerZ}},
          {"finger_right", pad, {0.0, -y, kFingerZ}}};
}

std::string GripperEnv::ModelXml() const {
  const std::vector<BoxGeom> gripper = GripperBoxes(0.0);
  const std::string finger_extra =
      "mass=\"0.05\" friction=\"1.5 0.02 0.0001\" condim=\"4\" rgba=\"0.3 0.3 0.3 1\"";
  std::string x = "<mujoco model=\"hydra_" + spec_.name + "\">\n";
  x += "<compiler angle=\"radian\" autolimits=\"true\"/>\n";
  x += "<option timestep=\"" + Fmt("%.9g", kPhysicsStep, 0, 0) +
       "\" cone=\"elliptic\" impratio=\"10\"/>\n";
  x += "<size njmax=\"600\" nconmax=\"200\"/>\n";
  x += "<worldbody>\n";
  x += BoxGeomXml(kTable, "friction=\"1 0.005 0.0001\" rgba=\"0.8 0.7 0.5 1\"");
  // The hand and its mocap target start at the same pose: the weld's relative pose is the identity.
  x += "<body name=\"hand_target\" mocap=\"true\" pos=\"0.5 0 0.3\" quat=\"0 1 0 0\"/>\n";
  x += "<body name=\"hand\" pos=\"0.5 0 0.3\" quat=\"0 1 0 0\">\n<freejoint name=\"hand\"/>\n";
  x += BoxGeomXml(gripper[0], "mass=\"0.3\" rgba=\"0.2 0.2 0.2 1\"");
  x += "<body name=\"finger_left\">\n<joint name=\"finger_left\" type=\"slide\" axis=\"0 1 0\" "
       "range=\"0 " +
       Fmt("%.9g", kFingerTravel, 0, 0) + "\" damping=\"15\"/>\n";
  x += BoxGeomXml(gripper[1], finger_extra) + "</body>\n";
  x += "<body name=\"finger_right\">\n<joint name=\"finger_right\" type=\"slide\" axis=\"0 -1 0\" "
       "range=\"0 " +
       Fmt("%.9g", kFingerTravel, 0, 0) + "\" damping=\"15\"/>\n";
  x += BoxGeomXml(gripper[2], finger_extra) + "</body>\n";
  x += "</body>\n";
  x += "<body name=\"object\" pos=\"0.5 -0.2 0.1\">\n<freejoint name=\"object\"/>\n";
  for (const BoxGeom& b : spec_.object_boxes) x += BoxGeomXml(b, spec_.object_geom_extra);
  x += "</body>\n";
  x += "<body name=\"fixture\" mocap=\"true\" pos=\"0.5 0.2 0\">\n";
  for (const BoxGeom& b : spec_.fixture_boxes)
    x += BoxGeomXml(b, "friction=\"1 0.005 0.0001\" rgba=\"0.4 0.5 0.7 1\"");
  x += "</body>\n</worldbody>\n";
  x += "<equality><weld body1=\"hand\" body2=\"hand_target\" solref=\"0.01 1\"/></equality>\n";
  x += "<contact><exclude body1=\"finger_left\" body2=\"finger_right\"/></contact>\n";
  x += "<actuator>\n";
  for (const char* f : {"finger_left", "finger_right"}) {
    x += std::string("<position name=\"") + f + "\" joint=\"" + f +
         "\" kp=\"2000\" ctrllimited=\"true\" ctrlrange=\"0 " + Fmt("%.9g", kFingerTravel, 0, 0) +
         "\" forcelimited=\"true\" forcerange=\"" +
         Fmt("%.9g %.9g", -kFingerForce, kFingerForce, 0) + "\"/>\n";
  }
  x += "</actuator>\n</mujoco>\n";
  return x;
}

Status GripperEnv::Create(TaskSpec spec, std::unique_ptr<TaskEnv>* out) {
  std::unique_ptr<GripperEnv> env(new GripperEnv(std::move(spec)));
  mju_user_warning = WarnOnStderr;
  Status s = LoadModelFromXml(env->ModelXml(), &env->model_);
  if (!s.ok()) return s;
  const mjModel* m = env->model_;
  env->data_ = mj_makeData(m);
  if (env->data_ == nullptr) return Status(StatusCode::kUnsupported, "MuJoCo: mj_makeData failed");
  const auto joint_qpos = [m](const char* name) {
    return m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, name)];
  };
  env->hand_qpos_ = joint_qpos("hand");
  env->object_qpos_ = joint_qpos("object");
  env->object_qvel_ = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "object")];
  env->finger_l_qpos_ = joint_qpos("finger_left");
  env->finger_r_qpos_ = joint_qpos("finger_right");
  env->hand_body_ = mj_name2id(m, mjOBJ_BODY, "hand");
  env->target_body_ = mj_name2id(m, mjOBJ_BODY, "hand_target");
  env->fixture_body_ = mj_name2id(m, mjOBJ_BODY, "fixture");
  env->finger_l_act_ = mj_name2id(m, mjOBJ_ACTUATOR, "finger_left");
  env->finger_r_act_ = mj_name2id(m, mjOBJ_ACTUATOR, "finger_right");
  env->Reset(0);
  *out = std::move(env);
  return Status::Ok();
}

GripperEnv::~GripperEnv() {
  if (data_ != nullptr) mj_deleteData(data_);
  if (model_ != nullptr) mj_deleteModel(model_);
}

void GripperEnv::SetMocap(int body, const std::array<double, 3>& pos,
                          const std::array<double, 4>& quat_xyzw) {
  const int id = model_->body_mocapid[body];
  for (int i = 0; i < 3; ++i) data_->mocap_pos[3 * id + i] = pos[i];
  FromXyzw(quat_xyzw, data_->mocap_quat + 4 * id);
}

void GripperEnv::Reset(uint64_t seed, const Perturbation& perturbation) {
  Rng rng(seed);
  const Placement p = spec_.place(&rng);
  noise_ = Rng(MixSeed(seed) ^ 0x6e6f697365ULL);  // "noise"
  perturbation_ = perturbation;
  tick_ = 0;
  mj_resetData(model_, data_);

  target_pos_ = p.gripper_position;
  target_quat_ = DownQuat(p.gripper_yaw);
  mjtNum* hand = data_->qpos + hand_qpos_;
  for (int i = 0; i < 3; ++i) hand[i] = target_pos_[i];
  FromXyzw(target_quat_, hand + 3);
  SetMocap(target_body_, target_pos_, target_quat_);
  data_->qpos[finger_l_qpos_] = kFingerTravel;
  data_->qpos[finger_r_qpos_] = kFingerTravel;
  data_->ctrl[finger_l_act_] = kFingerTravel;
  data_->ctrl[finger_r_act_] = kFingerTravel;

  mjtNum* object = data_->qpos + object_qpos_;
  for (int i = 0; i < 3; ++i) object[i] = p.object_position[i];
  FromXyzw(YawQuat(p.object_yaw), object + 3);
  fixture_yaw_ = p.fixture_yaw;
  SetMocap(fixture_body_, p.fixture_position, YawQuat(p.fixture_yaw));

  // Gravity compensation of the hand and fingers (their bodies are consecutive).
  for (int b = hand_body_; b < model_->nbody; ++b) {
    if (b != hand_body_ && model_->body_parentid[b] != hand_body_) continue;
    data_->xfrc_applied[6 * b + 2] = -model_->opt.gravity[2] * model_->body_mass[b];
  }
  instability_.clear();
  for (int i = 0; i < kSettleSteps; ++i) mj_step(model_, data_);
  CheckStability();
  data_->time = 0.0;

  scene_ = Scene{};
  for (const BoxGeom& b : GripperBoxes(kFingerTravel)) scene_.gripper.push_back(BoxPart(b));
  scene_.obstacles.push_back(BoxPart(kTable));
  for (const BoxGeom& b : spec_.fixture_boxes)
    scene_.obstacles.push_back(BoxPart(b, p.fixture_position, p.fixture_yaw));
  scene_.workspace = kWorkspace;
}

Observation GripperEnv::Observe() const {
  Observation o;
  const mjtNum* hand = data_->qpos + hand_qpos_;
  o.ee.position = {hand[0], hand[1], hand[2]};
  o.ee.quat_xyzw = ToXyzw(hand + 3);
  const TaskState s = State();
  o.gripper = s.gripper;
  o.object.reserve(kObjectDim);
  o.object.insert(o.object.end(), s.object_position.begin(), s.object_position.end());
  o.object.insert(o.object.end(), s.object_quat_xyzw.begin(), s.object_quat_xyzw.end());
  o.object.insert(o.object.end(), s.fixture_position.begin(), s.fixture_position.end());
  o.object.push_back(s.fixture_yaw);
  for (int i = 0; i < 3; ++i) o.object.push_back(s.object_position[i] - o.ee.position[i]);
  for (int i = 0; i < 3; ++i) o.object.push_back(s.fixture_position[i] - o.ee.position[i]);
  return o;
}

TaskState GripperEnv::State() const {
  TaskState s;
  const mjtNum* object = data_->qpos + object_qpos_;
  s.object_position = {object[0], object[1], object[2]};
  s.object_quat_xyzw = ToXyzw(object + 3);
  const int id = model_->body_mocapid[fixture_body_];
  s.fixture_position = {data_->mocap_pos[3 * id], data_->mocap_pos[3 * id + 1],
                        data_->mocap_pos[3 * id + 2]};
  s.fixture_yaw = fixture_yaw_;
  const double opening = data_->qpos[finger_l_qpos_] + data_->qpos[finger_r_qpos_];
  s.gripper = std::clamp(1.0 - opening / (2.0 * kFingerTravel), 0.0, 1.0);
  return s;
}

bool GripperEnv::Success() const { return spec_.success(State()); }

Status GripperEnv::Step(const std::array<double, kActionDim>& action) {
  for (int i = 0; i < kActionDim; ++i) {
    if (!std::isfinite(action[i])) {
      char text[96];
      std::snprintf(text, sizeof text, "%g", action[i]);
      return Status(StatusCode::kInvalidArgument, std::string("sim ") + spec_.name + ": action[" +
                                                      std::to_string(i) + "] (" + kDimNames[i] +
                                                      ") is " + text);
    }
  }
  std::array<double, 3> dpos{action[0], action[1], action[2]};
  if (perturbation_.action_noise_std > 0.0)
    for (double& d : dpos) d += noise_.Normal(0.0, perturbation_.action_noise_std);

  // The new target: moved by the delta, kept in kTargetBox and within kMaxTargetLead of the hand.
  const std::array<double, 3> from_pos = target_pos_;
  const std::array<double, 4> from_quat = target_quat_;
  const mjtNum* hand = data_->qpos + hand_qpos_;
  std::array<double, 3> lead{};
  double lead_norm = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double p = std::clamp(target_pos_[i] + dpos[i], kTargetBox.min[i], kTargetBox.max[i]);
    lead[i] = p - hand[i];
    lead_norm += lead[i] * lead[i];
  }
  lead_norm = std::sqrt(lead_norm);
  const double keep = lead_norm > kMaxTargetLead ? kMaxTargetLead / lead_norm : 1.0;
  for (int i = 0; i < 3; ++i) target_pos_[i] = hand[i] + keep * lead[i];
  target_quat_ = quat::Normalized(
      quat::Multiply(quat::FromRpy({action[3], action[4], action[5]}), target_quat_));

  const double opening = kFingerTravel * (1.0 - std::clamp(action[6], 0.0, 1.0));
  data_->ctrl[finger_l_act_] = opening;
  data_->ctrl[finger_r_act_] = opening;
  if (tick_ == perturbation_.push_tick)
    for (int i = 0; i < 3; ++i) data_->qvel[object_qvel_ + i] += perturbation_.push_velocity[i];

  // The target moves at constant rate over the tick.
  for (int k = 1; k <= kSubsteps; ++k) {
    const double t = static_cast<double>(k) / kSubsteps;
    std::array<double, 3> p;
    for (int i = 0; i < 3; ++i) p[i] = from_pos[i] + t * (target_pos_[i] - from_pos[i]);
    SetMocap(target_body_, p, quat::Slerp(from_quat, target_quat_, t));
    mj_step(model_, data_);
    CheckStability();
  }
  ++tick_;
  return Status::Ok();
}

void GripperEnv::CheckStability() {
  if (!instability_.empty()) return;
  for (const auto& w : kStateResets) {
    const mjWarningStat& stat = data_->warning[w.warning];
    if (stat.number == 0) continue;
    instability_ = std::string("MuJoCo ") + w.name + " at index " + std::to_string(stat.lastinfo) +
                   " on tick " + std::to_string(tick_) + ": the physics reset its state";
    return;
  }
}

}  // namespace hydra::sim
