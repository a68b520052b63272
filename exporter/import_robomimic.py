"""robomimic BC-RNN image checkpoint (.pth) -> HydraPolicy.

The .pth is a plain torch.save dict: model -> nets -> state_dict (keys
prefixed "policy."), config (JSON string), shape_metadata, algo_name "bc".
Eval semantics reproduced: frames / 255, center crop, one ResNet-18 +
SpatialSoftmax + Linear + ReLU per camera, features in sorted key order,
LSTM reset every rnn.horizon ticks, tanh head or 5-mode GMM (the runtime
returns the mean of the highest-logit component; robomimic samples).

Normalization as robomimic's RolloutPolicy applies it (algo/algo.py), into the
config's maps: obs_normalization_stats {key: {offset, scale} of shape [1, D]}
normalizes each low-dim observation (x - offset) / scale; action_normalization_stats
{action key: {offset, scale}} unnormalizes the action, split by train.action_keys
in order, raw = scale * a + offset. Refused: observation statistics of a model
with image inputs (robomimic's rollout fails on them at its current revision:
its statistics are CHW, the frames it normalizes HWC) and rot_6d action keys
(converted after unnormalizing: not an affine map).
"""
import json

import numpy as np
import torch

from exporter.import_common import (check_keys, check_position_grid, cpu_state, load_module,
                                    prefixed_shapes, spatial_softmax_shapes, temperature)
from models.checkpoint import read_checkpoint
from models.config import CameraSpec, LowDimSpec, ModelConfig, affine_map
from models.policy import HydraPolicy

ENCODER = "nets.encoder.nets.obs.obs_nets."
LSTM = "nets.rnn.nets."
DECODER = "nets.decoder.nets."
# robomimic registers these modules twice: VisualCore.backbone/pool are also
# VisualCore.nets[0]/[1], the decoder is also the RNN's per_step_net.
ALIASES = ((".backbone.nets.", ".nets.0.nets."), (".pool.", ".nets.1."),
           (DECODER, "nets.rnn.per_step_net.nets."))
GMM_HEADS = (("mean", "gmm_mean"), ("scale", "gmm_scale"), ("logits", "gmm_logits"))


def _require(cond, message):
    if not cond:
        raise ValueError("robomimic checkpoint: " + message)


def _one(value):
    """Randomizer settings are a single entry or (robomimic >= 0.4) a list of them."""
    if isinstance(value, list):
        _require(len(value) <= 1, f"only one obs randomizer is supported, got {value}")
        return value[0] if value else None
    return value


def config_from_checkpoint(ckpt):
    """ModelConfig from the checkpoint's config and shape_metadata."""
    _require(ckpt.get("algo_name") == "bc", f"algo_name is {ckpt.get('algo_name')!r}, not 'bc'")
    cfg = ckpt["config"]
    cfg = json.loads(cfg) if isinstance(cfg, str) else cfg
    meta = ckpt["shape_metadata"]
    algo, obs = cfg["algo"], cfg["observation"]
    rnn = algo["rnn"]
    _require(rnn.get("enabled") and rnn.get("rnn_type", "LSTM") == "LSTM"
             and not rnn.get("open_loop", False), "only closed-loop LSTM BC-RNN is supported")
    _require(not rnn.get("kwargs", {}).get("bidirectional", False),
             "bidirectional LSTM is not supported")
    _require(not algo.get("actor_layer_dims"), "actor_layer_dims must be empty (paper config), "
             f"got {algo.get('actor_layer_dims')}")
    modalities = obs["modalities"]
    _require(not any(modalities.get("goal", {}).values()), "goal observations are not supported")
    rgb = sorted(modalities["obs"].get("rgb", []))
    low = sorted(modalities["obs"].get("low_dim", []))
    other = [k for m, keys in modalities["obs"].items()
             if m not in ("rgb", "low_dim") for k in keys]
    _require(not other, f"only rgb and low_dim observations are supported, got {other}")
    enc = obs["encoder"]["rgb"]
    core = enc["core_kwargs"]
    _require(enc.get("core_class", "VisualCore") == "VisualCore"
             and core.get("backbone_class") == "ResNet18Conv"
             and core.get("pool_class") == "SpatialSoftmax"
             and not core.get("backbone_kwargs", {}).get("input_coord_conv", False)
             and not core.get("pool_kwargs", {}).get("output_variance", False),
             "rgb encoder must be VisualCore(ResNet18Conv, SpatialSoftmax)")
    crop = None
    if _one(enc.get("obs_randomizer_class")) is not None:
        _require(_one(enc["obs_randomizer_class"]) == "CropRandomizer",
                 f"unsupported randomizer {enc['obs_randomizer_class']}")
        kw = _one(enc["obs_randomizer_kwargs"])
        _require(kw.get("num_crops", 1) == 1 and not kw.get("pos_enc", False),
                 "CropRandomizer needs num_crops 1 and pos_enc false")
        crop = (kw["crop_height"], kw["crop_width"])
    shapes = meta["all_shapes"]
    cameras = []
    for name in rgb:
        c, h, w = shapes[name]
        _require(c == 3, f"{name}: {c} channels, expected 3")
        ch, cw = crop or (h, w)
        cameras.append(CameraSpec(name, h, w, ch, cw, "rgb", "rgb"))
    low_dim = [LowDimSpec(n, int(torch.Size(shapes[n]).numel())) for n in low]
    gmm = algo.get("gmm", {})
    inputs = _obs_normalization(ckpt, cfg, rgb, low_dim)
    action = _action_normalization(ckpt, cfg, meta["ac_dim"])
    return ModelConfig(
        cameras=cameras, low_dim=low_dim, feature_order=sorted(rgb + low),
        shared_trunk=False, image_scale=1.0 / 255.0,
        num_keypoints=core.get("pool_kwargs", {}).get("num_kp", 32),
        keypoint_feature_dim=core["feature_dimension"],
        lstm_layers=rnn["num_layers"], lstm_hidden=rnn["hidden_dim"], post_lstm_dim=0,
        action_dim=meta["ac_dim"], action_hidden=[],
        action_head="gmm" if gmm.get("enabled") else "deterministic",
        gmm_modes=gmm.get("num_modes", 5), mode_hidden=None, sparse_hidden=None,
        reset_every=rnn["horizon"], train_random_crop=crop is not None,
        input_normalization=inputs, action_normalization=action).validate()


def _stat(stats, key, dim, what):
    """(offset, scale) float32 [dim] of stats[key] (robomimic stores [1, ...] lists)."""
    _require(isinstance(stats.get(key), dict) and {"offset", "scale"} <= set(stats[key]),
             f"{what} has no offset/scale for '{key}'")
    out = []
    for part in ("offset", "scale"):
        v = np.asarray(stats[key][part], dtype=np.float32).reshape(-1)
        _require(v.size == dim, f"{what}['{key}']['{part}'] has {v.size} values, "
                 f"the model's '{key}' {dim}")
        out.append(v)
    return tuple(out)


def _obs_normalization(ckpt, cfg, rgb, low_dim):
    """{low-dim name: map} from obs_normalization_stats ({} without them)."""
    stats = ckpt.get("obs_normalization_stats")
    if stats is None:
        return {}
    _require(not rgb, f"obs_normalization_stats with image observations ({', '.join(rgb)}): "
             "robomimic's own rollout fails on them at its current revision (its statistics "
             "are CHW, the frames it normalizes HWC: a shape mismatch), so there is no "
             "behaviour to reproduce")
    _require(cfg.get("train", {}).get("hdf5_normalize_obs", False),
             "obs_normalization_stats is set but train.hdf5_normalize_obs is false "
             "(robomimic refuses to load it)")
    return {d.name: affine_map(*_stat(stats, d.name, d.dim, "obs_normalization_stats"))
            for d in low_dim}


def _action_normalization(ckpt, cfg, ac_dim):
    """The action's map from action_normalization_stats (None without them, or when identity)."""
    stats = ckpt.get("action_normalization_stats")
    if stats is None:
        return None
    train = cfg.get("train", {})
    keys = train.get("action_keys", ["actions"])
    action_config = train.get("action_config", {})
    offsets, scales = [], []
    for key in keys:
        fmt = action_config.get(key, {}).get("format")
        _require(fmt != "rot_6d", f"action key '{key}' has format rot_6d: robomimic converts it "
                 "to another rotation after unnormalizing, not an affine map")
        _require(isinstance(stats.get(key), dict) and "offset" in stats[key],
                 f"action_normalization_stats has no offset/scale for action key '{key}'")
        dim = int(np.asarray(stats[key]["offset"]).size)
        offset, scale = _stat(stats, key, dim, "action_normalization_stats")
        offsets.append(offset)
        scales.append(scale)
    offset, scale = np.concatenate(offsets), np.concatenate(scales)
    _require(offset.size == ac_dim, f"action_normalization_stats over train.action_keys {keys} "
             f"has {offset.size} dims, shape_metadata.ac_dim is {ac_dim}")
    if not offset.any() and np.all(scale == 1):
        return None  # robomimic's "normalization": None writes the identity
    return affine_map(offset, scale)


def _head_modules(policy):
    """(upstream decoder key, our Linear) pairs."""
    if policy.cfg.action_head == "gmm":
        return [(DECODER + up + ".", getattr(policy, ours)) for up, ours in GMM_HEADS]
    return [(DECODER + "action.", policy.action_net[0])]


def expected_shapes(policy):
    """Every key the checkpoint must hold with its shape, and the (key, alias) pairs."""
    cfg = policy.cfg
    out = {}
    for cam, enc in zip(cfg.cameras, policy.encoders):
        base = ENCODER + cam.name
        out.update(prefixed_shapes(base + ".backbone.nets.", enc.trunk))
        out.update(spatial_softmax_shapes(base + ".pool.", 512, cfg.num_keypoints,
                                          cam.crop_height, cam.crop_width))
        out.update(prefixed_shapes(base + ".nets.3.", enc.feature))
    out.update(prefixed_shapes(LSTM, policy.lstm))
    for prefix, lin in _head_modules(policy):
        out.update(prefixed_shapes(prefix, lin))
    pairs = [(key, key.replace(first, second, 1))
             for key in out for first, second in ALIASES if first in key]
    out.update({alias: out[key] for key, alias in pairs})
    return out, pairs


def _temperature(ckpt_cfg, state):
    """The one SpatialSoftmax temperature of all cameras (1.0 when the keys are missing)."""
    temps = {temperature(state, k) for k in
             (ENCODER + c.name + ".pool.temperature" for c in ckpt_cfg.cameras)
             if k in state and state[k].numel() == 1}
    _require(len(temps) <= 1, f"cameras use different SpatialSoftmax temperatures {temps}")
    return temps.pop() if temps else 1.0


def import_robomimic(path, trust=False):
    """Load a robomimic BC-RNN .pth into a HydraPolicy (eval mode)."""
    ckpt = read_checkpoint(path, trust)
    try:
        nets = ckpt["model"]
        nets = nets.get("nets", nets)
        cfg = config_from_checkpoint(ckpt)
    except (KeyError, TypeError) as e:
        raise ValueError(f"robomimic checkpoint {path}: cannot read model/config/shape_metadata "
                         f"({type(e).__name__}: {e})") from e
    state = cpu_state({k[len("policy."):]: v for k, v in nets.items() if k.startswith("policy.")})
    _require(len(state) == len(nets), "state_dict keys must all start with 'policy.'")
    cfg.keypoint_temperature = _temperature(cfg, state)
    policy = HydraPolicy(cfg)
    expected, pairs = expected_shapes(policy)
    check_keys(state, expected, f"robomimic checkpoint {path}")
    differ = [f"{a} != {b}" for a, b in pairs if not torch.equal(state[a], state[b])]
    _require(not differ, "aliased entries hold different values:\n  " + "\n  ".join(differ))
    for cam, enc in zip(cfg.cameras, policy.encoders):
        base = ENCODER + cam.name
        check_position_grid(state, base + ".pool.", cam.crop_height, cam.crop_width)
        load_module(enc.trunk, state, base + ".backbone.nets.")
        load_module(enc.keypoints.conv, state, base + ".pool.nets.")
        load_module(enc.feature, state, base + ".nets.3.")
    load_module(policy.lstm, state, LSTM)
    for prefix, lin in _head_modules(policy):
        load_module(lin, state, prefix)
    return policy.eval()
