#include "sim/expert.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "control/quaternion.h"
#include "sim/rng.h"

namespace hydra::sim {
namespace {

using Vec3 = std::array<double, 3>;

constexpr double kMaxStep = 0.025;    // m per tick
constexpr double kMaxRotStep = 0.25;  // rad per tick

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }
double WrapQuarter(double a) { return std::remainder(a, 0.5 * M_PI); }
double WrapHalf(double a) { return std::remainder(a, M_PI); }

// Yaw of a frame's local x axis about world z.
double YawOf(const std::array<double, 4>& q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  return std::atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z));
}

std::array<double, 4> DownQuat(double yaw) {
  return {std::cos(0.5 * yaw), std::sin(0.5 * yaw), 0.0, 0.0};
}

double Norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

struct ObjectView {
  Vec3 position;
  double yaw;
  Vec3 fixture;
  double fixture_yaw;
};

ObjectView View(const Observation& o) {
  const std::vector<double>& v = o.object;
  return {{v[0], v[1], v[2]}, YawOf({v[3], v[4], v[5], v[6]}), {v[7], v[8], v[9]}, v[10]};
}

class Human {
 public:
  Human(TaskEnv* env, uint64_t seed, ExpertEpisode* out)
      : env_(env), rng_(MixSeed(seed) ^ 0x68756d616eULL), out_(out) {}

  Rng& rng() { return rng_; }
  Observation obs() const { return env_->Observe(); }
  double yaw() const { return YawOf(env_->Observe().ee.quat_xyzw); }
  bool ok() const { return ok_; }

  // One tick: move by dpos, turn toward a downward gripper at `yaw`.
  void Act(Vec3 dpos, double target_yaw, double grip, bool click) {
    if (!ok_) return;
    if (env_->tick() >= env_->step_limit()) {
      ok_ = false;
      return;
    }
    const Observation o = env_->Observe();
    const double n = Norm(dpos);
    if (n > kMaxStep)
      for (double& d : dpos) d *= kMaxStep / n;
    const quat::Vec3 rpy = quat::ToRpy(
        quat::Multiply(DownQuat(target_yaw), quat::Conjugate(quat::Normalized(o.ee.quat_xyzw))));
    const double big = std::max({std::abs(rpy[0]), std::abs(rpy[1]), std::abs(rpy[2])});
    const double k = big > kMaxRotStep ? kMaxRotStep / big : 1.0;
    ExpertTick t;
    t.observation = o;
    t.action = {dpos[0], dpos[1], dpos[2], k * rpy[0], k * rpy[1], k * rpy[2], grip};
    t.click = click;
    if (!env_->Step(t.action).ok()) {
      ok_ = false;
      return;
    }
    t.success = env_->Success();
    out_->ticks.push_back(std::move(t));
  }

  // Low-pass hand tremor (AR(1)), m.
  Vec3 Shaky(double scale) {
    for (double& t : tremor_) t = 0.7 * t + rng_.Normal(0.0, scale);
    return tremor_;
  }

  // Sparse: a curved, smooth-in-time path to `goal` (cubic Bezier through two
  // control points pushed to one side and up, smoothstep timing, tremor, maybe
  // a hesitation), yaw blended to goal_yaw. The button stays up, or with
  // click_at_end is pressed once on the tick after arrival.
  void Reach(const Vec3& goal, double goal_yaw, double grip, bool click_at_end) {
    const Vec3 p0 = obs().ee.position;
    Vec3 d{goal[0] - p0[0], goal[1] - p0[1], goal[2] - p0[2]};
    const double len = Norm(d);
    Vec3 side{d[1], -d[0], 0.0};
    const double sn = std::hypot(side[0], side[1]);
    if (sn > 1e-9)
      for (double& s : side) s /= sn;
    const double sign = rng_.Sign();  // which side the hand swings out to: multimodal
    const double out1 = sign * rng_.Uniform(0.1, 0.35) * len;
    const double out2 = sign * rng_.Uniform(0.0, 0.3) * len;
    const double up = rng_.Uniform(0.0, 0.08);
    Vec3 c1, c2;
    for (int i = 0; i < 3; ++i) {
      c1[i] = p0[i] + d[i] / 3.0 + side[i] * out1;
      c2[i] = p0[i] + 2.0 * d[i] / 3.0 + side[i] * out2;
    }
    c1[2] += up;
    c2[2] += up * rng_.Uniform(0.3, 1.0);
    const double curve = Norm({c1[0] - p0[0], c1[1] - p0[1], c1[2] - p0[2]}) +
                         Norm({c2[0] - c1[0], c2[1] - c1[1], c2[2] - c1[2]}) +
                         Norm({goal[0] - c2[0], goal[1] - c2[1], goal[2] - c2[2]});
    const double speed = rng_.Uniform(0.009, 0.016);  // mean m per tick
    const int ticks = std::max(4, static_cast<int>(std::ceil(curve / speed)));
    const int pause_at = rng_.Chance(0.3) ? static_cast<int>(ticks * rng_.Uniform(0.3, 0.7)) : -1;
    const int pause = 2 + static_cast<int>(rng_.Uniform(0.0, 4.0));
    const double y0 = yaw();
    const double dyaw = Wrap(goal_yaw - y0);
    for (int k = 1; k <= ticks && ok_; ++k) {
      if (k == pause_at)
        for (int j = 0; j < pause; ++j) Act(Shaky(0.0006), yaw(), grip, false);
      const double u = static_cast<double>(k) / ticks;
      const double s = u * u * (3.0 - 2.0 * u);
      const double a = (1 - s) * (1 - s) * (1 - s), b = 3 * (1 - s) * (1 - s) * s,
                   c = 3 * (1 - s) * s * s, e = s * s * s;
      const Vec3 shake = Shaky(0.0008);
      const Vec3 here = obs().ee.position;
      Vec3 step;
      for (int i = 0; i < 3; ++i)
        step[i] = a * p0[i] + b * c1[i] + c * c2[i] + e * goal[i] + shake[i] - here[i];
      Act(step, y0 + s * dyaw, grip, false);
    }
    if (click_at_end) Act(Shaky(0.0005), yaw(), grip, true);
  }

  // Dense: small corrective moves (button held) toward goal(), which may
  // follow the observation, until within tol (and yaw within yaw_tol).
  void Servo(const std::function<Vec3()>& goal, const std::function<double()>& goal_yaw,
             double grip, double speed, double tol, int max_ticks, double yaw_tol = 1e9) {
    for (int k = 0; k < max_ticks && ok_; ++k) {
      const Vec3 g = goal();
      const Vec3 here = obs().ee.position;
      Vec3 err{g[0] - here[0], g[1] - here[1], g[2] - here[2]};
      const double yaw_err = Wrap(goal_yaw() - yaw());
      if (Norm(err) < tol && std::abs(yaw_err) < yaw_tol && k >= 2) break;
      Vec3 step{0.5 * err[0], 0.5 * err[1], 0.5 * err[2]};
      const double n = Norm(step);
      if (n > speed)
        for (double& s : step) s *= speed / n;
      for (double& s : step) s += rng_.Normal(0.0, 0.0005);
      Act(step, yaw() + 0.5 * yaw_err, grip, true);
    }
  }

  void Hold(double grip, int ticks) {
    for (int k = 0; k < ticks; ++k) {
      Vec3 jitter{rng_.Normal(0, 0.0003), rng_.Normal(0, 0.0003), 0.0};
      Act(jitter, yaw(), grip, true);
    }
  }

  // Dense: straight up or down to height z where the hand is, yaw kept.
  void ToHeight(double z, double grip, double speed, double tol, int max_ticks) {
    Servo(
        [this, z] {
          Vec3 p = obs().ee.position;
          p[2] = z;
          return p;
        },
        [this] { return yaw(); }, grip, speed, tol, max_ticks);
  }

  // The human's imprecision at a waypoint, in xy.
  Vec3 Miss(const Vec3& p, double s) {
    return {p[0] + rng_.Normal(0, s), p[1] + rng_.Normal(0, s), p[2]};
  }

 private:
  TaskEnv* env_;
  Rng rng_;
  ExpertEpisode* out_;
  Vec3 tremor_{};
  bool ok_ = true;
};

// Carry to a click above the lift point, then a reach to above `place`.
void Carry(Human* h, const Vec3& place, double place_yaw) {
  const Vec3 here = h->obs().ee.position;
  Vec3 lift = h->Miss(here, 0.02);
  lift[2] = h->rng().Uniform(0.17, 0.23);
  h->Reach(lift, h->yaw() + h->rng().Normal(0, 0.1), 1.0, true);
  h->Reach(place, place_yaw, 1.0, false);
}

// How far (m, std per axis in xy) the human's free-space reach lands from
// where the contact phase starts: the dense phase then corrects it, so the
// demos teach the correction a policy needs when its own waypoint is off.
constexpr double kArrivalMiss = 0.015;

void Transport(Human* h) {
  const double block_half = 0.0225;
  const auto block = [h] { return View(h->obs()); };
  // Fingers square to the block: its yaw modulo a quarter turn, nearest the hand's.
  const auto grasp_yaw = [h, block] { return h->yaw() + WrapQuarter(block().yaw - h->yaw()); };
  Vec3 hover = block().position;
  hover[2] = h->rng().Uniform(0.1, 0.14);
  h->Reach(h->Miss(hover, kArrivalMiss), grasp_yaw() + h->rng().Normal(0, 0.03), 0.0, false);
  h->Servo(
      [&] {
        Vec3 p = block().position;
        p[2] = block_half + 0.002;
        return p;
      },
      grasp_yaw, 0.0, 0.01, 0.003, 40, 0.03);
  h->Hold(1.0, 5);
  h->ToHeight(0.1, 1.0, 0.012, 0.006, 12);
  // Above the bin, with the block (not the hand) over its centre.
  const auto place = [h, block](double z) {
    const Observation o = h->obs();
    const ObjectView v = View(o);
    return Vec3{v.fixture[0] - (v.position[0] - o.ee.position[0]),
                v.fixture[1] - (v.position[1] - o.ee.position[1]), z};
  };
  Carry(h, h->Miss(place(h->rng().Uniform(0.15, 0.18)), kArrivalMiss),
        h->yaw() + h->rng().Normal(0, 0.2));
  h->Servo([&] { return place(0.05); }, [h] { return h->yaw(); }, 1.0, 0.01, 0.006, 30);
  h->Hold(0.0, 4);
  h->ToHeight(0.14, 0.0, 0.012, 0.01, 6);
}

void Insert(Human* h) {
  const double handle = 0.0485;  // grasp point: on the handle's axis, nut-frame x
  const auto nut = [h] { return View(h->obs()); };
  const auto grasp_yaw = [h, nut] { return h->yaw() + WrapHalf(nut().yaw - h->yaw()); };
  const auto grasp_point = [nut, handle](double z) {
    const ObjectView v = nut();
    return Vec3{v.position[0] + handle * std::cos(v.yaw), v.position[1] + handle * std::sin(v.yaw),
                z};
  };
  h->Reach(h->Miss(grasp_point(h->rng().Uniform(0.1, 0.13)), kArrivalMiss),
           grasp_yaw() + h->rng().Normal(0, 0.03), 0.0, false);
  h->Servo([&] { return grasp_point(0.012); }, grasp_yaw, 0.0, 0.01, 0.002, 40, 0.02);
  h->Hold(1.0, 5);
  h->ToHeight(0.12, 1.0, 0.012, 0.006, 12);
  // The hand pose that puts the nut over the post, aligned (a quarter turn's symmetry).
  const auto turn = [nut] {
    const ObjectView v = nut();
    return WrapQuarter(v.fixture_yaw - v.yaw);
  };
  const auto over_post = [h, nut, turn](double z) {
    const Observation o = h->obs();
    const ObjectView v = View(o);
    const double t = turn(), c = std::cos(t), s = std::sin(t);
    const double ox = v.position[0] - o.ee.position[0], oy = v.position[1] - o.ee.position[1];
    return Vec3{v.fixture[0] - (c * ox - s * oy), v.fixture[1] - (s * ox + c * oy), z};
  };
  Carry(h, h->Miss(over_post(h->rng().Uniform(0.15, 0.17)), kArrivalMiss),
        h->yaw() + turn() + h->rng().Normal(0, 0.03));
  // Align over the post (button held), then descend while aligned.
  for (int k = 0; k < 80 && h->ok(); ++k) {
    const Observation o = h->obs();
    const ObjectView v = View(o);
    const double ex = v.fixture[0] - v.position[0], ey = v.fixture[1] - v.position[1];
    const double eyaw = WrapQuarter(v.fixture_yaw - v.yaw);
    const bool aligned = std::hypot(ex, ey) < 0.002 && std::abs(eyaw) < 0.03;
    if (v.position[2] < 0.03) break;
    Vec3 step{0.5 * ex + h->rng().Normal(0, 0.0003), 0.5 * ey + h->rng().Normal(0, 0.0003),
              aligned ? -0.008 : 0.0};
    const double n = std::hypot(step[0], step[1]);
    if (n > 0.008) step[0] *= 0.008 / n, step[1] *= 0.008 / n;
    h->Act(step, h->yaw() + 0.6 * eyaw, 1.0, true);
  }
  h->Hold(0.0, 4);
  h->ToHeight(0.14, 0.0, 0.012, 0.01, 6);
}

}  // namespace

std::vector<bool> DenseTicks(const std::vector<bool>& c) {
  const size_t n = c.size();
  std::vector<bool> dense(n, false);
  for (size_t t = 0; t < n; ++t)
    dense[t] = c[t] && ((t > 0 && c[t - 1]) || (t + 1 < n && c[t + 1]));
  return dense;
}

Status RunExpert(TaskEnv* env, uint64_t seed, ExpertEpisode* out) {
  *out = ExpertEpisode{};
  if (env->name() != "transport" && env->name() != "insert")
    return Status(StatusCode::kInvalidArgument,
                  "sim expert: no plan for task '" + env->name() + "'");
  env->Reset(seed);
  Human h(env, seed, out);
  if (env->name() == "transport") {
    Transport(&h);
  } else {
    Insert(&h);
  }
  out->success = env->Success();
  std::vector<bool> clicks;
  for (const ExpertTick& t : out->ticks) clicks.push_back(t.click);
  for (bool d : DenseTicks(clicks)) out->dense_ticks += d ? 1 : 0;
  return Status::Ok();
}

}  // namespace hydra::sim
