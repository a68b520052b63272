"""Synthetic upstream checkpoints with exactly the key names and shapes of
tests/fixtures/checkpoints/*.json (taken from the upstream code's models),
random values, realistic BatchNorm statistics, saved in the upstream layouts.

Shape-dependent buffers (SpatialSoftmax pos_x/pos_y) follow the image and
crop size chosen, so tests may use smaller images than the real configs."""
import json
import os

import numpy as np
import torch
import torch.nn as nn
import torchvision

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIXTURES = os.path.join(REPO, "tests", "fixtures", "checkpoints")


def key_list(name):
    with open(os.path.join(FIXTURES, name + ".json")) as f:
        return json.load(f)


def trunk_hw(h, w):
    """ResNet-18 output size (computed here, independently of the importer)."""
    for _ in range(5):
        h, w = (h + 1) // 2, (w + 1) // 2
    return h, w


def position_grid(crop_h, crop_w):
    h, w = trunk_hw(crop_h, crop_w)
    gx, gy = np.meshgrid(np.linspace(-1, 1, w), np.linspace(-1, 1, h))
    return (torch.tensor(gx.reshape(1, -1), dtype=torch.float32),
            torch.tensor(gy.reshape(1, -1), dtype=torch.float32))


def random_tensor(key, shape, dtype, g):
    """A plausible random value for an upstream tensor, chosen by its name and rank."""
    leaf = key.rsplit(".", 1)[-1]
    if dtype == "int64":
        return torch.full(shape, 100, dtype=torch.int64)
    if "torch_stds" in key:
        return torch.rand(shape, generator=g) * 0.2 + 0.05
    if "torch_means" in key:
        return torch.randn(shape, generator=g) * 0.3
    if leaf == "running_var":
        return torch.rand(shape, generator=g) + 0.5
    if leaf == "running_mean" or leaf == "bias" and "_l" not in key:
        return (torch.rand(shape, generator=g) - 0.5) * 0.2
    if leaf == "weight" and len(shape) == 1:  # BatchNorm scale
        return torch.rand(shape, generator=g) * 0.4 + 0.8
    if "_l" in leaf:  # LSTM weight_ih_l0 / bias_hh_l1 ...: torch's default init
        k = (shape[0] // 4) ** -0.5
        return (torch.rand(shape, generator=g) * 2 - 1) * k
    fan_in = int(np.prod(shape[1:]))
    return torch.randn(shape, generator=g) * (2.0 / fan_in) ** 0.5


def random_state(entries, seed, grid=None, temperature=1.0):
    """{key: tensor} for [key, shape, dtype] entries; pos_x/pos_y from `grid`."""
    g = torch.Generator().manual_seed(seed)
    state = {}
    for key, shape, dtype in entries:
        leaf = key.rsplit(".", 1)[-1]
        if leaf in ("pos_x", "pos_y"):
            state[key] = grid[0 if leaf == "pos_x" else 1].clone()
        elif leaf == "temperature":
            state[key] = torch.full(shape, temperature)
        else:
            state[key] = random_tensor(key, tuple(shape), dtype, g)
    return state


def calibrate_trunk(state, prefix, frames_to_input, frames):
    """Set the trunk's BatchNorm running statistics from a forward over `frames`
    (cumulative average, as if trained on them), so eval activations are well scaled."""
    trunk = nn.Sequential(*list(torchvision.models.resnet18().children())[:-2])
    trunk.load_state_dict({k: state[prefix + k] for k in trunk.state_dict()})
    for m in trunk.modules():
        if isinstance(m, nn.BatchNorm2d):
            m.reset_running_stats()
            m.momentum = None
    trunk.train()
    with torch.no_grad():
        trunk(frames_to_input(frames))
    for k, v in trunk.state_dict().items():
        state[prefix + k] = v.clone()


def _without_images(spec):
    """The key list of the same policy with its low-dim observations only: no visual
    encoders (robomimic gives low-dim keys no network), the LSTM input narrowed."""
    low = [k for k in spec["obs_key_concat_order"] if not k.endswith("_image")]
    width = sum(spec["obs_feature_dims"][k] for k in low)
    entries = [[k, [s[0], width] if k == "nets.rnn.nets.weight_ih_l0" else s, d]
               for k, s, d in spec["state_dict"] if ".obs_nets." not in k]
    return dict(spec, obs_key_concat_order=low, state_dict=entries,
                aliased_state_dict_entries=[a for a in spec["aliased_state_dict_entries"]
                                            if ".obs_nets." not in a[0]])


def robomimic_checkpoint(path, gmm, seed=0, temperature=1.0, images=True, obs_stats=None,
                         action_stats=None, action_config=None):
    """A robomimic BC-RNN .pth with the key list's names and shapes (84x84, crop 76).

    images=False: the low-dim observations only. obs_stats / action_stats: {key:
    (offset, scale)} saved as robomimic's TrainUtils.save_model does (nested lists of
    shape [1, D]), with train.hdf5_normalize_obs and train.action_keys / action_config
    ({action key: {"normalization": ..., "format": ...}}, default one key "actions")."""
    spec = key_list("robomimic_bc_rnn_gmm_keys" if gmm else "robomimic_bc_rnn_keys")
    if not images:
        spec = _without_images(spec)
    native, crop = 84, 76
    state = random_state(spec["state_dict"], seed, position_grid(crop, crop), temperature)
    rgb = [k for k in spec["obs_key_concat_order"] if k.endswith("_image")]
    low = [k for k in spec["obs_key_concat_order"] if k not in rgb]
    g = torch.Generator().manual_seed(seed + 1)
    off = (native - crop) // 2
    for cam in rgb:
        frames = torch.randint(0, 256, (4, native, native, 3), dtype=torch.uint8, generator=g)
        calibrate_trunk(state, f"nets.encoder.nets.obs.obs_nets.{cam}.backbone.nets.",
                        lambda f: (f.float() / 255).permute(0, 3, 1, 2)[:, :, off:off + crop,
                                                                       off:off + crop], frames)
    for first, second in spec["aliased_state_dict_entries"]:
        state[second] = state[first]  # one tensor under two names, as in robomimic
    action_config = action_config or {"actions": {"normalization": None}}
    config = {
        "algo_name": "bc",
        "train": {"seq_length": 10, "hdf5_normalize_obs": obs_stats is not None,
                  "action_keys": list(action_config), "action_config": action_config},
        "algo": {"actor_layer_dims": [],
                 "gmm": dict(enabled=gmm, num_modes=5, min_std=0.0001,
                             std_activation="softplus", low_noise_eval=True),
                 "rnn": dict(enabled=True, horizon=10, hidden_dim=1000, rnn_type="LSTM",
                             num_layers=2, open_loop=False, kwargs={"bidirectional": False})},
        "observation": {
            "modalities": {"obs": {"low_dim": low, "rgb": rgb, "depth": [], "scan": []},
                           "goal": {"low_dim": [], "rgb": [], "depth": [], "scan": []}},
            "encoder": {"rgb": {
                "core_class": "VisualCore",
                "core_kwargs": {"feature_dimension": 64, "flatten": True,
                                "backbone_class": "ResNet18Conv",
                                "backbone_kwargs": {"pretrained": False,
                                                    "input_coord_conv": False},
                                "pool_class": "SpatialSoftmax",
                                "pool_kwargs": {"num_kp": 32, "learnable_temperature": False,
                                                "temperature": temperature, "noise_std": 0.0,
                                                "output_variance": False}},
                "obs_randomizer_class": "CropRandomizer",
                "obs_randomizer_kwargs": {"crop_height": crop, "crop_width": crop,
                                          "num_crops": 1, "pos_enc": False}}}}}
    dims = spec["obs_feature_dims"]
    shapes = {k: [3, native, native] if k in rgb else [dims[k]]
              for k in spec["obs_key_concat_order"]}
    ckpt = {"model": {"nets": {"policy." + k: v for k, v in state.items()}},
            "config": json.dumps(config), "algo_name": "bc",
            "env_metadata": {"env_name": "Lift", "type": 1, "env_kwargs": {}},
            "shape_metadata": {"ac_dim": 7, "all_shapes": shapes,
                               "all_obs_keys": sorted(shapes), "use_images": bool(rgb)},
            "variable_state": {"epoch": 600}}
    as_lists = lambda stats: {k: {"offset": np.asarray(o, np.float32).reshape(1, -1).tolist(),
                                  "scale": np.asarray(s, np.float32).reshape(1, -1).tolist()}
                              for k, (o, s) in stats.items()}
    if obs_stats is not None:
        ckpt["obs_normalization_stats"] = as_lists(obs_stats)
    if action_stats is not None:
        ckpt["action_normalization_stats"] = as_lists(action_stats)
    torch.save(ckpt, path)
    return ckpt


def muse_checkpoint(path, native=(240, 320), crop=(216, 288), seed=0):
    """A muse HYDRA model.pt with the coffee key list's names and shapes."""
    spec = key_list("muse_hydra_coffee_keys")
    state = random_state(spec["state_dict"], seed, position_grid(*crop))
    g = torch.Generator().manual_seed(seed + 1)
    top, left = (native[0] - crop[0]) // 2, (native[1] - crop[1]) // 2
    frames = torch.randint(0, 256, (4, *native, 3), dtype=torch.uint8, generator=g)
    calibrate_trunk(state, "vision_encoder.net.net.",
                    lambda f: f.float().permute(0, 3, 1, 2)[:, :, top:top + crop[0],
                                                            left:left + crop[1]], frames)
    torch.save({"step": 5000, "model": state}, path)
    return state


def muse_facts(path, native=(240, 320), crop=(216, 288)):
    spec = key_list("muse_hydra_coffee_keys")
    facts = {"cameras": [{"name": n, "height": native[0], "width": native[1],
                          "crop_height": crop[0], "crop_width": crop[1]}
                         for n in spec["img_embedding_order"]],
             "low_dim": [n for n in spec["decoder_input_order"] if n != "img_embedding"],
             "flush_horizon": spec["flush_horizon"]}
    with open(path, "w") as f:
        json.dump(facts, f)
    return facts
