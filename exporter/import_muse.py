"""HYDRA authors' (muse) model.pt -> HydraPolicy.

model.pt is {"step": N, "model": state_dict}; it carries no config, so the
facts it lacks come from a small JSON file:

  {"cameras": [{"name": "image", "height": 240, "width": 320,
                "crop_height": 216, "crop_width": 288}, {"name": "ego_image", ...}],
   "low_dim": ["ee_position", "ee_orientation", "gripper_pos"],
   "flush_horizon": 10}

Cameras are listed in img_embedding order; low_dim in decoder input order.
Optional: per camera "frame_channels"/"model_channels" ("rgb"/"bgr"), and
"decoder_input_order" (low-dim names plus "img_embedding"; default: low_dim
then img_embedding). Everything else is derived from tensor shapes and
cross-checked: keypoints, LSTM size, head widths, low-dim sizes (from
proprio_encoder.torch_means), and the crop against the SpatialSoftmax grid.

Eval semantics: raw 0..255 frames (no /255), one shared ResNet-18, muse's
random eval crop replaced by the center crop (offset (12, 16) for 240x320 ->
216x288), 2K keypoint coordinates per camera with no Linear, LSTM reset every
flush_horizon ticks, post-LSTM Linear, mode/action heads on it, SparseNet on
x_t, waypoint = out * torch_stds + torch_means, quaternion renormalized.
"""
import json
import re

import torch

from exporter.import_common import (check_keys, check_position_grid, cpu_state, load_module,
                                    prefixed_shapes, spatial_softmax_shapes, temperature)
from models.checkpoint import read_checkpoint
from models.config import CameraSpec, LowDimSpec, ModelConfig
from models.policy import HydraPolicy

TRUNK = "vision_encoder.net.net."
POOL = "vision_encoder.net.net.8."
DEC = "action_decoder."
LSTM = DEC + "decoder.recurrent_net."
POST = DEC + "decoder.net.0."
MODE = DEC + "mode_head."
ACTION = DEC + "action_head."
SPARSE = DEC + "sparse_decoder.net."
PROPRIO = "proprio_encoder."
WAYPOINT_NAMES = ("target/ee_position", "target/ee_orientation")
# Sizes of the released coffee config, used only to keep deriving when a key
# is missing; check_keys then reports that key.
COFFEE = {"keypoints": 64, "hidden": 1000, "layers": 2, "width": 1000, "action": 7}


def _size(state, key, axis, default):
    t = state.get(key)
    return t.shape[axis] if t is not None and t.dim() > axis else default


def _mlp_widths(state, prefix):
    """Output width of each Linear of an upstream Sequential MLP, in index order."""
    pat = re.compile(re.escape(prefix) + r"(\d+)\.(weight|bias)$")
    indices = sorted({int(m.group(1)) for m in map(pat.match, state) if m})
    return [_size(state, f"{prefix}{i}.weight", 0, _size(state, f"{prefix}{i}.bias", 0, 0))
            for i in indices]


def _split(widths, what):
    if len(widths) < 2:
        raise ValueError(f"muse checkpoint: {what} has {len(widths)} Linear layers, expected >= 2")
    return widths[:-1], widths[-1]


def read_facts(path):
    with open(path) as f:
        facts = json.load(f)
    missing = [k for k in ("cameras", "low_dim", "flush_horizon") if k not in facts]
    if missing:
        raise ValueError(f"muse facts {path}: missing {missing}")
    return facts


def config_from_state(state, facts):
    """ModelConfig from the facts plus everything the tensor shapes fix."""
    try:
        cameras = [CameraSpec(**c) for c in facts["cameras"]]
    except TypeError as e:
        raise ValueError(f"muse facts: each camera needs name, height, width, crop_height, "
                         f"crop_width ({e})") from e
    low = [LowDimSpec(n, _size(state, f"{PROPRIO}torch_means.{n}", 0, 1))
           for n in facts["low_dim"]]
    order = facts.get("decoder_input_order", list(facts["low_dim"]) + ["img_embedding"])
    if sorted(order) != sorted(list(facts["low_dim"]) + ["img_embedding"]):
        raise ValueError(f"muse facts: decoder_input_order {order} must list the low_dim "
                         "names and img_embedding")
    feature_order = []
    for name in order:
        feature_order += [c.name for c in cameras] if name == "img_embedding" else [name]
    layers = len({m.group(1) for m in
                  map(re.compile(re.escape(LSTM) + r"\w+_l(\d+)$").match, state) if m})
    action_hidden, action_dim = _split(_mlp_widths(state, ACTION), "action_head")
    mode_hidden, _ = _split(_mlp_widths(state, MODE), "mode_head")
    sparse_hidden, _ = _split(_mlp_widths(state, SPARSE), "sparse_decoder")
    return ModelConfig(
        cameras=cameras, low_dim=low, feature_order=feature_order, shared_trunk=True,
        image_scale=1.0,
        num_keypoints=_size(state, POOL + "nets.weight", 0, COFFEE["keypoints"]),
        keypoint_temperature=temperature(state, POOL + "temperature")
        if _size(state, POOL + "temperature", 0, 0) == 1 else 1.0,
        keypoint_feature_dim=0, lstm_layers=layers or COFFEE["layers"],
        lstm_hidden=_size(state, LSTM + "weight_hh_l0", 1, COFFEE["hidden"]),
        post_lstm_dim=_size(state, POST + "weight", 0, COFFEE["width"]),
        action_dim=action_dim or COFFEE["action"], action_hidden=action_hidden,
        mode_hidden=mode_hidden, sparse_hidden=sparse_hidden, waypoint_gripper=False,
        reset_every=int(facts["flush_horizon"]), train_random_crop=True).validate()


def expected_shapes(policy):
    cfg = policy.cfg
    cam = cfg.cameras[0]
    enc = policy.encoders[0]
    out = prefixed_shapes(TRUNK, enc.trunk)
    out.update(spatial_softmax_shapes(POOL, 512, cfg.num_keypoints, cam.crop_height,
                                      cam.crop_width))
    out.update(prefixed_shapes(LSTM, policy.lstm))
    out.update(prefixed_shapes(POST, policy.post_lstm))
    out.update(prefixed_shapes(MODE, policy.mode_net))
    out.update(prefixed_shapes(ACTION, policy.action_net))
    out.update(prefixed_shapes(SPARSE, policy.sparse_net))
    for stat in ("torch_means", "torch_stds"):
        for d in cfg.low_dim:
            out[f"{PROPRIO}{stat}.{d.name}"] = (d.dim,)
        out[f"{stat}.action"] = (cfg.action_dim,)
        out[f"{stat}.{WAYPOINT_NAMES[0]}"] = (3,)
        out[f"{stat}.{WAYPOINT_NAMES[1]}"] = (4,)
    return out


def import_muse(path, facts_path, trust=False):
    """Load a muse HYDRA model.pt into a HydraPolicy (eval mode)."""
    ckpt = read_checkpoint(path, trust)
    if not isinstance(ckpt, dict) or "model" not in ckpt:
        raise ValueError(f"muse checkpoint {path}: expected a dict with 'model' (a state_dict)")
    state = cpu_state(ckpt["model"])
    policy = HydraPolicy(config_from_state(state, read_facts(facts_path)))
    check_keys(state, expected_shapes(policy), f"muse checkpoint {path}")
    cam = policy.cfg.cameras[0]
    check_position_grid(state, POOL, cam.crop_height, cam.crop_width)
    enc = policy.encoders[0]
    load_module(enc.trunk, state, TRUNK)
    load_module(enc.keypoints.conv, state, POOL + "nets.")
    load_module(policy.lstm, state, LSTM)
    load_module(policy.post_lstm, state, POST)
    load_module(policy.mode_net, state, MODE)
    load_module(policy.action_net, state, ACTION)
    load_module(policy.sparse_net, state, SPARSE)
    # Proprio and action statistics are saved but unused at eval (inputs and
    # the dense action are not normalized); only the waypoint is unnormalized.
    mean = torch.cat([state[f"torch_means.{n}"] for n in WAYPOINT_NAMES])
    std = torch.cat([state[f"torch_stds.{n}"] for n in WAYPOINT_NAMES])
    policy.set_normalization(waypoint=(mean.numpy(), std.numpy()))
    return policy.eval()
