"""The model config: one JSON document that fixes a HYDRA / BC-RNN policy.

The same document is stored inside the blob and read by the C++ runtime
(runtime/config/model_config.cc), so every field here has a C++ twin and a
validation rule there. Quaternions are xyzw; mode index 1 = dense.

Normalization (robomimic's convention), each map {"offset": [..], "scale": [..]}
per element: a low-dim input enters the network as (x - offset) / scale
(input_normalization, by input name); the action, every GMM mean and the
waypoint leave it as scale * y + offset (action_normalization,
waypoint_normalization), so outputs are in robot units. None or absent: the
identity. The values are float32 (the runtime's precision) and written to
JSON exactly.
"""
import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

FORMAT = "hydra-policy"
CHANNEL_ORDERS = ("rgb", "bgr")
ACTION_HEADS = ("deterministic", "gmm")


@dataclass
class CameraSpec:
    """One camera: raw frames arrive as uint8 HxWx3 at (height, width)."""
    name: str
    height: int
    width: int
    crop_height: int  # center crop at eval (== height for no crop)
    crop_width: int
    frame_channels: str = "rgb"  # channel order of the frames the robot delivers
    model_channels: str = "rgb"  # channel order the network was trained on
    # Optional {"height", "width", "interpolation": "linear" | "area"}: frames
    # are resized to the model's size before the crop (written by the
    # exporter's --camera-size; absent from the JSON when None).
    resize: Optional[dict] = None

    @property
    def scaled_size(self):
        """(height, width) of the frame after the optional resize."""
        return (self.resize["height"], self.resize["width"]) if self.resize else (self.height, self.width)

    @property
    def crop_offset(self):
        """Top-left of the eval center crop: int((H - h) / 2) as robomimic."""
        h, w = self.scaled_size
        return ((h - self.crop_height) // 2, (w - self.crop_width) // 2)


@dataclass
class LowDimSpec:
    name: str
    dim: int


def affine_map(offset, scale):
    """A normalization map {"offset", "scale"} of float32 values (as Python floats)."""
    as_list = lambda v: [float(x) for x in np.asarray(v, dtype=np.float32).reshape(-1)]
    return {"offset": as_list(offset), "scale": as_list(scale)}


def check_affine_map(m, dim, what):
    """ValueError naming `what` unless m is {"offset", "scale"} of `dim` finite values,
    every scale > 0."""
    if not isinstance(m, dict) or sorted(m) != ["offset", "scale"]:
        raise ValueError(f"{what}: must be {{'offset': [...], 'scale': [...]}}, got {m!r}")
    for key in ("offset", "scale"):
        v = m[key]
        if not isinstance(v, (list, tuple)) or len(v) != dim:
            raise ValueError(f"{what}.{key}: must be a list of {dim} numbers, got {v!r}")
        for i, x in enumerate(v):
            with np.errstate(over="ignore"):  # a value past float32 becomes inf, refused below
                f = float(np.float32(x)) if isinstance(x, (int, float)) else math.nan
            if not math.isfinite(f) or (key == "scale" and not f > 0):
                rule = "finite and > 0" if key == "scale" else "finite"
                raise ValueError(f"{what}.{key}[{i}] is {x!r}; every {key} must be {rule}")


@dataclass
class ModelConfig:
    cameras: List[CameraSpec] = field(default_factory=list)
    low_dim: List[LowDimSpec] = field(default_factory=list)
    # Concatenation order of the step input x_t: camera and low-dim names.
    feature_order: List[str] = field(default_factory=list)
    shared_trunk: bool = True        # one ResNet-18 for all cameras
    image_scale: float = 1.0         # 1.0 (authors: raw 0..255) or 1/255 (robomimic)
    num_keypoints: int = 32          # SpatialSoftmax keypoints per camera
    keypoint_temperature: float = 1.0
    keypoint_feature_dim: int = 0    # >0: Linear(2K -> dim) + ReLU after SpatialSoftmax
    lstm_layers: int = 2
    lstm_hidden: int = 1000
    post_lstm_dim: int = 0           # >0: Linear(hidden -> dim), no activation
    action_dim: int = 7
    action_hidden: List[int] = field(default_factory=list)
    action_head: str = "deterministic"
    gmm_modes: int = 5
    mode_hidden: Optional[List[int]] = None    # None: no mode head (BC-RNN)
    sparse_hidden: Optional[List[int]] = None  # None: no SparseNet
    waypoint_gripper: bool = False   # SparseNet also predicts a gripper value
    reset_every: int = 10            # LSTM state -> zeros when tick % reset_every == 0
    train_random_crop: bool = True   # training-time crop augmentation (eval: center)
    # Normalization maps (see the module docstring): {low-dim name: map}; map or None.
    input_normalization: Dict[str, Dict[str, List[float]]] = field(default_factory=dict)
    action_normalization: Optional[Dict[str, List[float]]] = None
    waypoint_normalization: Optional[Dict[str, List[float]]] = None

    # ----- derived sizes -----
    @property
    def camera_feature_dim(self):
        return self.keypoint_feature_dim or 2 * self.num_keypoints

    @property
    def input_dim(self):
        return len(self.cameras) * self.camera_feature_dim + sum(d.dim for d in self.low_dim)

    @property
    def embed_dim(self):
        return self.post_lstm_dim or self.lstm_hidden

    @property
    def waypoint_dim(self):
        return 7 + (1 if self.waypoint_gripper else 0)

    @property
    def num_trunks(self):
        if not self.cameras:
            return 0
        return 1 if self.shared_trunk else len(self.cameras)

    def validate(self):
        names = [c.name for c in self.cameras] + [d.name for d in self.low_dim]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate input names: {names}")
        if sorted(self.feature_order) != sorted(names):
            raise ValueError(f"feature_order {self.feature_order} must list exactly {names}")
        for c in self.cameras:
            if c.resize is not None:
                _check_resize(c)
            h, w = c.scaled_size
            if not (0 < c.crop_height <= h and 0 < c.crop_width <= w):
                raise ValueError(f"camera {c.name}: crop {c.crop_height}x{c.crop_width} "
                                 f"does not fit {h}x{w}")
            if c.frame_channels not in CHANNEL_ORDERS or c.model_channels not in CHANNEL_ORDERS:
                raise ValueError(f"camera {c.name}: channel order must be one of {CHANNEL_ORDERS}")
        if self.action_head not in ACTION_HEADS:
            raise ValueError(f"action_head must be one of {ACTION_HEADS}")
        if self.input_dim <= 0 or self.lstm_layers <= 0 or self.lstm_hidden <= 0:
            raise ValueError("input, LSTM layers and hidden size must be positive")
        if self.reset_every <= 0:
            raise ValueError("reset_every must be positive")
        dims = {d.name: d.dim for d in self.low_dim}
        for name, m in self.input_normalization.items():
            if name not in dims:
                raise ValueError(f"input_normalization names {name!r}, not a low-dim input "
                                 f"(inputs: {sorted(dims)})")
            check_affine_map(m, dims[name], f"input_normalization.{name}")
        if self.action_normalization is not None:
            check_affine_map(self.action_normalization, self.action_dim, "action_normalization")
        if self.waypoint_normalization is not None:
            if self.sparse_hidden is None:
                raise ValueError("waypoint_normalization is set but the model has no SparseNet")
            check_affine_map(self.waypoint_normalization, self.waypoint_dim,
                             "waypoint_normalization")
        return self

    # ----- JSON -----
    def to_dict(self):
        """The JSON document; unset normalization fields are left out (as before they existed)."""
        d = dataclasses.asdict(self)
        for key in ("input_normalization", "action_normalization", "waypoint_normalization"):
            if not d[key]:
                del d[key]
        d["format"] = FORMAT
        for cam in d["cameras"]:
            if cam["resize"] is None:
                del cam["resize"]
        return d

    def to_json(self):
        return json.dumps(self.to_dict(), sort_keys=True)

    @staticmethod
    def from_dict(d):
        d = dict(d)
        fmt = d.pop("format", FORMAT)
        if fmt != FORMAT:
            raise ValueError(f"not a {FORMAT} config: format={fmt!r}")
        d["cameras"] = [CameraSpec(**c) for c in d.get("cameras", [])]
        d["low_dim"] = [LowDimSpec(**x) for x in d.get("low_dim", [])]
        return ModelConfig(**d).validate()

    @staticmethod
    def from_json(text):
        return ModelConfig.from_dict(json.loads(text))

    @staticmethod
    def preset(name):
        if name not in PRESETS:
            raise ValueError(f"unknown preset {name!r} (one of {', '.join(PRESETS)})")
        return PRESETS[name]().validate()


def _check_resize(c):
    r = c.resize
    if sorted(r) != ["height", "interpolation", "width"]:
        raise ValueError(f"camera {c.name}: resize needs exactly height, width, interpolation")
    if not (isinstance(r["height"], int) and isinstance(r["width"], int)
            and r["height"] > 0 and r["width"] > 0):
        raise ValueError(f"camera {c.name}: resize height and width must be positive integers")
    if r["interpolation"] not in ("linear", "area"):
        raise ValueError(f"camera {c.name}: resize interpolation must be 'linear' or 'area'")
    if r["interpolation"] == "area" and (c.height % r["height"] or c.width % r["width"]):
        raise ValueError(f"camera {c.name}: 'area' needs an integer downscale, but "
                         f"{c.height}x{c.width} -> {r['height']}x{r['width']} is not one")


PROPRIO = [LowDimSpec("ee_position", 3), LowDimSpec("ee_orientation", 4), LowDimSpec("gripper_pos", 1)]


def _authors(size, crop, hidden=1000, head=1000):
    """The HYDRA authors' layout: two cameras through one shared trunk, raw 0..255."""
    cams = [CameraSpec(n, size[0], size[1], crop[0], crop[1], "rgb", "bgr")
            for n in ("image", "ego_image")]
    return ModelConfig(
        cameras=cams, low_dim=list(PROPRIO),
        feature_order=[d.name for d in PROPRIO] + ["image", "ego_image"],
        shared_trunk=True, image_scale=1.0, num_keypoints=32,
        lstm_layers=2, lstm_hidden=hidden, post_lstm_dim=head,
        action_dim=7, action_hidden=[head, head], mode_hidden=[head, head],
        sparse_hidden=[head, head, head])


def _robomimic_bc_rnn():
    """robomimic BC-RNN image policy: own trunk per camera, /255, crop 76, sorted keys."""
    cam = CameraSpec("agentview_image", 84, 84, 76, 76, "rgb", "rgb")
    low = [LowDimSpec("robot0_eef_pos", 3), LowDimSpec("robot0_eef_quat", 4),
           LowDimSpec("robot0_gripper_qpos", 2)]
    return ModelConfig(
        cameras=[cam], low_dim=low,
        feature_order=sorted([cam.name] + [d.name for d in low]),
        shared_trunk=False, image_scale=1.0 / 255.0, num_keypoints=32, keypoint_feature_dim=64,
        lstm_layers=2, lstm_hidden=400, post_lstm_dim=0, action_dim=7, action_hidden=[],
        mode_hidden=None, sparse_hidden=None)


def _low_dim():
    """Low-dim HYDRA (sim square): proprio + object state, LSTM 2x400, heads 200."""
    low = list(PROPRIO) + [LowDimSpec("object", 14)]
    return ModelConfig(
        cameras=[], low_dim=low, feature_order=[d.name for d in low],
        lstm_layers=2, lstm_hidden=400, post_lstm_dim=400, action_dim=7,
        action_hidden=[200, 200], mode_hidden=[200, 200], sparse_hidden=[200, 200, 200])


PRESETS = {
    "authors_84": lambda: _authors((84, 84), (84, 84)),
    "authors_128": lambda: _authors((128, 128), (128, 128)),
    "authors_real": lambda: _authors((240, 320), (216, 288)),
    "robomimic_bc_rnn": _robomimic_bc_rnn,
    "low_dim": _low_dim,
}
