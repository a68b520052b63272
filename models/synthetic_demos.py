"""Synthetic reach-grasp-insert demonstrations, labelled with a demonstrator's button.

A simulated human moves a gripper (pointing down, yaw only) at 10 Hz with the
real robot's action layout [dpos m (3), drpy rad (3), gripper 0 open / 1 close]:

    reach    (sparse)  curved, noisy path to above the peg            button up
    grasp    (dense)   fine descent, close, lift                      button held
    lift     (sparse)  up to a carry height, then one click there     single click
    carry    (sparse)  curved path to above the hole                  button up
    insert   (dense)   slow descent with small corrections, release   button held to the end

Observations: ee_position (3), ee_orientation (4, xyzw), gripper_pos (1, 0 open .. 1 closed),
object (8: peg xyz, peg yaw, hole xyz, hole yaw), and optionally a top-down
camera 'image' (uint8 HxWx3) from models.synthetic_render.

    python3 -m models.synthetic_demos --out demos.hdf5 --demos 20 [--image-size 84] \
        [--config-out model.json --hidden 64]
"""
import argparse

import numpy as np

from models.config import CameraSpec, LowDimSpec, ModelConfig
from models.datasets.episode import Episode
from models.synthetic_render import render_scene

MAX_STEP = 0.025     # m per tick (the real robot's waypoint-controller limit)
MAX_YAW_STEP = 0.25  # rad per tick
GRASP_Z = 0.03       # gripper height at which the peg is held
HOVER_Z = 0.12       # pre-grasp / pre-insert height


def down_quat(yaw):
    """xyzw quaternion of a downward gripper rotated by yaw about world z: Rz(yaw) * Rx(pi)."""
    return np.array([np.cos(yaw / 2), np.sin(yaw / 2), 0.0, 0.0])


class Demonstrator:
    """Integrates the human's commands and records (observation, action, click) per tick."""

    def __init__(self, rng, pos, yaw, peg, peg_yaw, hole, hole_yaw):
        self.rng = rng
        self.pos, self.yaw, self.grip = np.array(pos, float), float(yaw), 0.0
        self.peg, self.peg_yaw = np.array(peg, float), float(peg_yaw)
        self.hole, self.hole_yaw = np.array(hole, float), float(hole_yaw)
        self.ticks = []
        self.tremor = np.zeros(3)

    def act(self, dpos, dyaw, grip_cmd, click):
        dpos = np.asarray(dpos, float)
        norm = np.linalg.norm(dpos)
        if norm > MAX_STEP:
            dpos = dpos * (MAX_STEP / norm)
        dyaw = float(np.clip(dyaw, -MAX_YAW_STEP, MAX_YAW_STEP))
        self.ticks.append(dict(pos=self.pos.copy(), yaw=self.yaw, grip=self.grip, peg=self.peg.copy(),
                               peg_yaw=self.peg_yaw, click=bool(click),
                               action=np.r_[dpos, 0.0, 0.0, dyaw, float(grip_cmd)]))
        held = self.grip > 0.8
        self.pos = self.pos + dpos + self.rng.normal(0, 0.0003, 3)  # tracking error
        self.yaw += dyaw
        self.grip += float(np.clip(grip_cmd - self.grip, -0.4, 0.4))
        if held:
            self.peg = self.pos.copy()
            self.peg_yaw = self.yaw

    def shaky(self, scale):
        """Low-pass hand tremor (AR(1)), in metres."""
        self.tremor = 0.7 * self.tremor + self.rng.normal(0, scale, 3)
        return self.tremor

    def reach(self, goal, goal_yaw, grip_cmd, click_at_end):
        """Sparse: a curved, smooth-in-time path (quadratic Bezier, smoothstep timing) to goal.

        The button stays up, or with click_at_end gets one press on the arrival tick."""
        p0, p1 = self.pos.copy(), np.asarray(goal, float)
        d = p1 - p0
        side = np.cross(d, [0, 0, 1.0])
        side /= np.linalg.norm(side) + 1e-9
        ctrl = (p0 + p1) / 2 + side * self.rng.normal(0, 0.25 * np.linalg.norm(d)) \
            + [0, 0, self.rng.uniform(0, 0.05)]
        length = np.linalg.norm(ctrl - p0) + np.linalg.norm(p1 - ctrl)
        ticks = max(4, int(np.ceil(1.5 * length / self.rng.uniform(0.012, 0.02))))
        y0 = self.yaw
        for k in range(1, ticks + 1):
            s = 3 * (k / ticks) ** 2 - 2 * (k / ticks) ** 3
            want = (1 - s) ** 2 * p0 + 2 * (1 - s) * s * ctrl + s ** 2 * p1 + self.shaky(0.0008)
            self.act(want - self.pos, y0 + s * (goal_yaw - y0) - self.yaw, grip_cmd, False)
        if click_at_end:
            self.act(self.shaky(0.0005), 0.0, grip_cmd, True)

    def servo(self, goal, goal_yaw, grip_cmd, speed, tol, max_ticks):
        """Dense: small corrective moves toward goal, button held."""
        for _ in range(max_ticks):
            err = np.asarray(goal, float) - self.pos
            if np.linalg.norm(err) < tol:
                break
            step = err * 0.4
            n = np.linalg.norm(step)
            if n > speed:
                step *= speed / n
            self.act(step + self.rng.normal(0, 0.0008, 3), 0.4 * (goal_yaw - self.yaw), grip_cmd, True)

    def hold(self, grip_cmd, ticks):
        for _ in range(ticks):
            self.act(self.rng.normal(0, 0.0005, 3), 0.0, grip_cmd, True)


def demonstrate(rng):
    """One episode's ticks (list of dicts) from a randomly placed scene."""
    peg = np.r_[rng.uniform(0.35, 0.6), rng.uniform(-0.25, 0.25), GRASP_Z]
    while True:
        hole = np.r_[rng.uniform(0.35, 0.6), rng.uniform(-0.25, 0.25), 0.0]
        if np.linalg.norm(hole[:2] - peg[:2]) > 0.15:
            break
    peg_yaw, hole_yaw = rng.uniform(-0.6, 0.6, 2)
    start = np.r_[rng.uniform(0.35, 0.55), rng.uniform(-0.15, 0.15), rng.uniform(0.3, 0.4)]
    human = Demonstrator(rng, start, rng.uniform(-0.4, 0.4), peg, peg_yaw, hole, hole_yaw)
    miss = lambda s: np.r_[rng.normal(0, s, 2), 0.0]  # the human's imprecision at a waypoint

    human.reach(np.r_[peg[:2], HOVER_Z] + miss(0.006), peg_yaw + rng.normal(0, 0.03), 0.0, False)
    human.servo(np.r_[peg[:2], GRASP_Z], peg_yaw, 0.0, speed=0.008, tol=0.003, max_ticks=30)
    human.hold(1.0, 4)
    human.servo(np.r_[peg[:2], 0.09], human.yaw, 1.0, speed=0.01, tol=0.004, max_ticks=12)
    carry_z = rng.uniform(0.18, 0.22)
    human.reach(np.r_[human.pos[:2] + miss(0.02)[:2], carry_z], human.yaw, 1.0, True)
    human.reach(np.r_[hole[:2], HOVER_Z] + miss(0.006), hole_yaw + rng.normal(0, 0.03), 1.0, False)
    human.servo(np.r_[hole[:2], 0.06], hole_yaw, 1.0, speed=0.006, tol=0.003, max_ticks=30)
    human.hold(0.0, 3)
    human.servo(np.r_[hole[:2], 0.1], human.yaw, 0.0, speed=0.01, tol=0.005, max_ticks=6)
    return human.ticks, hole, hole_yaw


def make_episode(rng, name, image_size=None):
    ticks, hole, hole_yaw = demonstrate(rng)
    pos = np.array([t["pos"] for t in ticks])
    yaw = np.array([t["yaw"] for t in ticks])
    peg = np.array([t["peg"] for t in ticks])
    peg_yaw = np.array([t["peg_yaw"] for t in ticks])
    grip = np.array([t["grip"] for t in ticks])
    n = len(ticks)
    obs = {"ee_position": pos.astype(np.float32),
           "ee_orientation": np.stack([down_quat(y) for y in yaw]).astype(np.float32),
           "gripper_pos": grip.reshape(n, 1).astype(np.float32),
           "object": np.c_[peg, peg_yaw, np.tile(np.r_[hole, hole_yaw], (n, 1))].astype(np.float32)}
    if image_size:
        obs["image"] = np.stack([render_scene(p, y, g, q, qy, hole, hole_yaw, image_size)
                                 for p, y, g, q, qy in zip(pos, yaw, grip, peg, peg_yaw)])
    return Episode(name=name, obs=obs,
                   actions=np.array([t["action"] for t in ticks], dtype=np.float32),
                   clicks=np.array([t["click"] for t in ticks]),
                   rewards=(np.arange(n) == n - 1).astype(np.float32),
                   dones=(np.arange(n) == n - 1).astype(np.float32))


def make_demos(count, seed=0, image_size=None):
    """count episodes named demo_0.. from one seeded stream; image_size: None or pixels (square)."""
    rng = np.random.default_rng(seed)
    return [make_episode(rng, f"demo_{i}", image_size) for i in range(count)]


def task_config(image_size=None, hidden=64, keypoints=16):
    """A small HYDRA config whose inputs match these demos (low-dim, plus 'image' if rendered).

    Images are scaled to [0, 1] and random-cropped to 90% in training. Use
    image_size >= 64: a crop under 64 px leaves ResNet-18 a 1x1 map, where
    SpatialSoftmax keypoints are constant (and the runtime needs crops >= 32)."""
    low = [LowDimSpec("ee_position", 3), LowDimSpec("ee_orientation", 4),
           LowDimSpec("gripper_pos", 1), LowDimSpec("object", 8)]
    cams = []
    if image_size:
        crop = int(round(0.9 * image_size))
        cams = [CameraSpec("image", image_size, image_size, crop, crop, "rgb", "rgb")]
    return ModelConfig(
        cameras=cams, low_dim=low, feature_order=[d.name for d in low] + [c.name for c in cams],
        image_scale=1.0 / 255.0, num_keypoints=keypoints, lstm_layers=2, lstm_hidden=hidden,
        post_lstm_dim=hidden, action_dim=7, action_hidden=[hidden, hidden],
        mode_hidden=[hidden, hidden], sparse_hidden=[hidden, hidden, hidden]).validate()


def main(argv=None):
    from models.datasets.convert import write_dataset
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help=".hdf5 file or a directory for per-episode npz")
    p.add_argument("--demos", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--image-size", type=int, default=0,
                   help="render a square top-down camera (>= 64 for useful keypoints)")
    p.add_argument("--valid-fraction", type=float, help="HDF5: also write mask/train, mask/valid")
    p.add_argument("--config-out", help="also write a matching model config JSON here")
    p.add_argument("--hidden", type=int, default=64, help="layer width of that config")
    args = p.parse_args(argv)
    eps = make_demos(args.demos, args.seed, args.image_size or None)
    write_dataset(args.out, eps, valid_fraction=args.valid_fraction)
    print(f"wrote {args.out}: {len(eps)} demos, {sum(len(e) for e in eps)} steps")
    if args.config_out:
        with open(args.config_out, "w") as f:
            f.write(task_config(args.image_size or None, args.hidden).to_json())
        print(f"wrote {args.config_out}")


if __name__ == "__main__":
    main()
