"""Sensitive fixtures (issue 11): seeded policies whose statistics behave like
trained ones, each with a recorded episode, on which int8 convs lose decisions.

- BatchNorm statistics estimated (train-mode cumulative average) from rendered
  scenes at the trunk's real input scale (raw 0..255 for the authors, /255 for
  robomimic); BatchNorm scales U(0.8, 1.2), shifts U(-0.1, 0.1);
- LSTM, keypoint-feature, post-LSTM and head weights N(0, (1.5 / sqrt(fan_in))^2),
  biases U(-0.1, 0.1);
- keypoint maps that are not sharply peaked: the 1x1 keypoint projection is
  N(0, (1 / sqrt(512))^2), so the softmax over the 7x9 (3x3) map stays broad;
- decisions with small margins: the mode head's last bias puts the float
  policy's dense-minus-sparse margin on this episode at the middle of the
  widest gap among its middle half of ticks (both modes occur, the smallest
  margin is a few hundredths); the GMM logits' biases centre each component's
  logit over the episode, then, of GMM_TRIES seeded nudges that leave at
  least 3 components chosen, take the one with the widest smallest gap
  between the two best logits (the choice moves between components, with no
  exact ties).

Episodes: the synthetic peg task's demonstrator (models/synthetic_demos.py)
rendered by models/synthetic_render.py, sampled at TICKS evenly spaced ticks:
camera 0 the top-down view, camera 1 a view that follows the gripper, both
with a lighting gradient and sensor noise.

Layouts: `authors_real` is the authors' real-robot layout (240x320 frames,
216x288 crop, shared trunk, 64 keypoints, LSTM 2x1000, heads 1000);
`robomimic_gmm` robomimic's BC-RNN GMM image policy (2 cameras 84x84, crop
76, a trunk per camera, /255, 32 keypoints -> Linear 64, LSTM 2x1000, 5 modes).
Nothing is shrunk.

usage: python3 tests/python/sensitive_fixtures.py OUT_DIR
writes OUT_DIR/NAME.pt (a hydra-rt checkpoint for export --checkpoint) and
OUT_DIR/NAME_episode.npz (obs/<key> arrays) for each layout."""
import dataclasses
import os
import sys

import numpy as np
import torch
import torch.nn as nn

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if REPO not in sys.path:
    sys.path.insert(0, REPO)

from models.checkpoint import save_policy_checkpoint  # noqa: E402
from models.config import CameraSpec, LowDimSpec, ModelConfig  # noqa: E402
from models.policy import HydraPolicy, calibrate_batchnorm_on  # noqa: E402
from models.synthetic_demos import demonstrate, down_quat  # noqa: E402
from models.synthetic_render import render_scene  # noqa: E402
from exporter.reference import record  # noqa: E402

TICKS = 30
CALIBRATION_FRAMES = 8
WEIGHT_GAIN = 1.5
GMM_TRIES = 500


def authors_real_config():
    return dataclasses.replace(ModelConfig.preset("authors_real"), num_keypoints=64).validate()


def robomimic_gmm_config():
    cams = [CameraSpec(n, 84, 84, 76, 76) for n in ("agentview_image", "robot0_eye_in_hand_image")]
    low = [LowDimSpec("robot0_eef_pos", 3), LowDimSpec("robot0_eef_quat", 4),
           LowDimSpec("robot0_gripper_qpos", 2)]
    return ModelConfig(
        cameras=cams, low_dim=low, feature_order=sorted([c.name for c in cams + low]),
        shared_trunk=False, image_scale=1.0 / 255.0, num_keypoints=32, keypoint_feature_dim=64,
        lstm_layers=2, lstm_hidden=1000, action_dim=7, action_head="gmm", gmm_modes=5).validate()


LAYOUTS = {"authors_real": authors_real_config, "robomimic_gmm": robomimic_gmm_config}


def _camera_frames(ticks, hole, hole_yaw, size, rng):
    """Per tick: the top-down view and a gripper-following view, uint8 [T, H, W, 3] each."""
    h, w = size
    centre = np.array([0.5, 0.0])  # the scene point at the middle of the image
    fixed, follow = [], []
    light = 0.8 + 0.35 * np.linspace(0, 1, h)[:, None, None] * np.linspace(1, 0.7, w)[None, :, None]
    for t in ticks:
        pos, peg = t["pos"], t["peg"]
        shift = np.r_[centre - pos[:2], 0.0]
        for views, offset in ((fixed, 0.0), (follow, shift)):
            img = render_scene(pos + offset, t["yaw"], t["grip"], peg + offset, t["peg_yaw"],
                               hole + offset, hole_yaw, (h, w))
            img = img * light + rng.normal(0, 4, img.shape)
            views.append(np.clip(np.rint(img), 0, 255).astype(np.uint8))
    return np.stack(fixed), np.stack(follow)


def episode(cfg, seed, ticks=TICKS):
    """{input name: [T, ...]} from one demonstration, sampled at `ticks` evenly spaced ticks."""
    rng = np.random.default_rng(seed)
    demo, hole, hole_yaw = demonstrate(rng)
    picked = [demo[i] for i in np.linspace(0, len(demo) - 1, ticks).round().astype(int)]
    cam = cfg.cameras[0]
    fixed, follow = _camera_frames(picked, hole, hole_yaw, (cam.height, cam.width), rng)
    pos = np.array([t["pos"] for t in picked], np.float32)
    quat = np.array([down_quat(t["yaw"]) for t in picked], np.float32)
    grip = np.array([[t["grip"]] for t in picked], np.float32)
    fingers = np.c_[grip, -grip] * 0.04  # robomimic's two finger positions
    low = {"ee_position": pos, "ee_orientation": quat, "gripper_pos": grip,
           "robot0_eef_pos": pos, "robot0_eef_quat": quat, "robot0_gripper_qpos": fingers}
    obs = {c.name: f for c, f in zip(cfg.cameras, (fixed, follow))}
    obs.update({d.name: low[d.name] for d in cfg.low_dim})
    return obs


def _trained_like_weights(policy, g):
    for m in policy.modules():
        if isinstance(m, nn.BatchNorm2d):
            m.weight.data.uniform_(0.8, 1.2, generator=g)
            m.bias.data.uniform_(-0.1, 0.1, generator=g)
    layers = [m for m in policy.modules() if isinstance(m, nn.Linear)]
    for m in layers:
        m.weight.data.normal_(0, WEIGHT_GAIN / m.in_features ** 0.5, generator=g)
        m.bias.data.uniform_(-0.1, 0.1, generator=g)
    for name, p in policy.lstm.named_parameters():
        if name.startswith("weight"):
            p.data.normal_(0, WEIGHT_GAIN / p.shape[1] ** 0.5, generator=g)
        else:
            p.data.uniform_(-0.1, 0.1, generator=g)
    for enc in policy.encoders:
        enc.keypoints.conv.weight.data.normal_(0, 512 ** -0.5, generator=g)
        enc.keypoints.conv.bias.data.uniform_(-0.1, 0.1, generator=g)


def _small_margin_shift(d):
    """A shift that puts 0 in the middle of the widest gap among the middle half of `d`."""
    s = np.sort(d)
    lo, hi = len(s) // 4, 3 * len(s) // 4
    gaps = np.diff(s[lo:hi + 1])
    i = lo + int(np.argmax(gaps))
    return (s[i] + s[i + 1]) / 2


def _top_gap(logits):
    top = np.sort(logits, axis=-1)
    return top[:, -1] - top[:, -2]


def _gmm_bias_shift(logits, seed):
    """-mean logit per component plus the best of GMM_TRIES nudges (see the module doc)."""
    rng = np.random.default_rng(seed)
    base = -logits.mean(axis=0)
    best, best_gap = base, -1.0
    for _ in range(GMM_TRIES):
        shift = base + rng.normal(0, 0.2 * logits.std(), logits.shape[1])
        shifted = logits + shift
        if len(np.unique(shifted.argmax(-1))) >= 3 and _top_gap(shifted).min() > best_gap:
            best, best_gap = shift, _top_gap(shifted).min()
    return best


def _small_margin_decisions(policy, obs, seed):
    """Sets the last biases of the mode head and GMM logits (see the module doc)."""
    out = record(policy, obs)
    with torch.no_grad():
        if policy.mode_net is not None:
            shift = _small_margin_shift(out["mode_logits"][:, 1] - out["mode_logits"][:, 0])
            last = policy.mode_net[-1]
            last.bias[1] -= float(shift) / 2
            last.bias[0] += float(shift) / 2
        if policy.cfg.action_head == "gmm":
            shift = _gmm_bias_shift(out["gmm_logits"], seed)
            policy.gmm_logits.bias += torch.from_numpy(shift.astype(np.float32))


def sensitive_policy(name, seed=0):
    """(HydraPolicy, episode {input: [T, ...]}) of layout `name` (see LAYOUTS)."""
    cfg = LAYOUTS[name]()
    torch.manual_seed(seed)
    policy = HydraPolicy(cfg)
    g = torch.Generator().manual_seed(seed)
    _trained_like_weights(policy, g)
    calibration = episode(cfg, seed + 1, ticks=CALIBRATION_FRAMES)
    calibrate_batchnorm_on(policy, [{k: torch.from_numpy(v)[None]
                                     for k, v in calibration.items()}])
    obs = episode(cfg, seed + 2)
    _small_margin_decisions(policy, obs, seed)
    return policy.eval(), obs


def write_episode(path, obs):
    np.savez(path, **{"obs/" + k: v for k, v in obs.items()})


def main(out_dir):
    torch.set_num_threads(max(1, torch.get_num_threads()))
    os.makedirs(out_dir, exist_ok=True)
    for name in LAYOUTS:
        policy, obs = sensitive_policy(name)
        save_policy_checkpoint(os.path.join(out_dir, name + ".pt"), policy)
        write_episode(os.path.join(out_dir, name + "_episode.npz"), obs)
        print(f"wrote {out_dir}/{name}.pt and {name}_episode.npz ({TICKS} ticks)")


if __name__ == "__main__":
    main(sys.argv[1])
