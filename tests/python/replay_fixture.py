"""A small policy, episode and scene whose `hydra-rt run --events` replay
rejects, latches, times out and reaches waypoints.

The policy (tests/fixtures/small_two_camera.json, seeded random weights) is
made to always pick sparse mode and to predict one waypoint W = (0.5, 0, 0.3)
with the identity orientation (its waypoint normalization has a tiny std).
The recorded end effector slides along y at x = 0 from y = -0.4 to 0, then
along x to W. A wall at x = 0.25 covers y < -0.1: while the end effector is
below y ≈ -0.14 the gripper box's straight path to W crosses it and the latch
is rejected (collision with "wall"); after that W is latched and, with a 0.5 s
timeout, released on timeout and latched again until the end effector reaches W.

usage: /usr/bin/python3 tests/python/replay_fixture.py OUT_DIR
writes OUT_DIR/m.hblob, OUT_DIR/episode.npz and OUT_DIR/scene.json."""
import json
import os
import sys

import numpy as np
import torch

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, REPO)

from exporter.export import export_policy  # noqa: E402
from models.config import ModelConfig  # noqa: E402
from models.policy import random_policy  # noqa: E402

WAYPOINT = (0.5, 0.0, 0.3)
TICKS = 40
SCENE = {
    "workspace": {"min": [-1, -1, -0.5], "max": [1, 1, 1]},
    "gripper": [{"name": "hand", "shape": "box", "size": [0.04, 0.04, 0.04]}],
    "obstacles": [
        {"name": "wall", "shape": "box", "size": [0.02, 0.5, 0.6],
         "pose": {"position": [0.25, -0.35, 0.3], "quat_xyzw": [0, 0, 0, 1]}},
        {"name": "table", "shape": "box", "size": [2, 2, 0.1],
         "pose": {"position": [0, 0, -0.1], "quat_xyzw": [0, 0, 0, 1]}}]}


def sparse_policy():
    cfg = ModelConfig.from_json(open(os.path.join(REPO, "tests/fixtures/small_two_camera.json")).read())
    policy = random_policy(cfg, seed=3)
    last = policy.mode_net[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.tensor([4.0, -4.0]))  # [sparse, dense]: always sparse
    mean = [*WAYPOINT, 0, 0, 0, 1, 0]
    policy.set_normalization(waypoint=(mean, [1e-4] * len(mean)))
    return policy


def episode(ticks=TICKS, seed=0):
    """obs/<input> arrays plus a dataset's unrelated keys (done: bool)."""
    half = ticks // 2
    pos = np.zeros((ticks, 3), np.float32)
    pos[:half, 1] = np.linspace(-0.4, 0.0, half)
    pos[half:, 0] = np.linspace(0.0, WAYPOINT[0], ticks - half)
    pos[:, 2] = WAYPOINT[2]
    rng = np.random.default_rng(seed)
    obs = {"ee_position": pos,
           "ee_orientation": np.tile(np.float32([0, 0, 0, 1]), (ticks, 1)),
           "gripper_pos": np.zeros((ticks, 1), np.float32),
           "image": rng.integers(0, 256, (ticks, 48, 64, 3), dtype=np.uint8),
           "ego_image": rng.integers(0, 256, (ticks, 48, 64, 3), dtype=np.uint8)}
    arrays = {"obs/" + k: v for k, v in obs.items()}
    arrays["done"] = np.arange(ticks) == ticks - 1
    arrays["actions"] = np.zeros((ticks, 7), np.float32)
    return arrays


def write(out_dir):
    """(blob, episode, scene) paths in out_dir."""
    paths = [os.path.join(out_dir, n) for n in ("m.hblob", "episode.npz", "scene.json")]
    export_policy(sparse_policy(), paths[0])
    np.savez(paths[1], **episode())
    with open(paths[2], "w") as f:
        json.dump(SCENE, f, indent=1)
    return paths


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__.rsplit("\n\n", 1)[1])
    os.makedirs(sys.argv[1], exist_ok=True)
    print("\n".join(write(sys.argv[1])))
