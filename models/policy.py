"""PyTorch reference HYDRA policy (eval semantics the C++ runtime must match).

x_t = concat(per camera: ResNet-18 trunk -> SpatialSoftmax [-> Linear+ReLU],
             low-dim inputs, each normalized (x - offset) / scale) in config.feature_order
DenseNet:  LSTM -> [Linear] = e_t -> action head (tanh, or GMM) and mode head
SparseNet: MLP on x_t -> normalized waypoint
Outputs leave in robot units (scale * y + offset: the action, every GMM mean,
the waypoint, whose quaternion is then renormalized); the *_normalized outputs
are the same before that map, what the loss compares with normalized targets.
"""
import copy

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision

from models.config import ModelConfig, affine_map


def mlp(in_dim, hidden, out_dim):
    """Linear layers with ReLU between them and no final activation."""
    layers, d = [], in_dim
    for h in hidden:
        layers += [nn.Linear(d, h), nn.ReLU()]
        d = h
    layers.append(nn.Linear(d, out_dim))
    return nn.Sequential(*layers)


def resnet18_trunk():
    """torchvision resnet18 without avgpool and fc: [3,H,W] -> [512,ceil(H/32),ceil(W/32)]."""
    net = torchvision.models.resnet18()
    return nn.Sequential(*list(net.children())[:-2])


def trunk_output_hw(h, w):
    for _ in range(5):  # conv1, maxpool, layer2, layer3, layer4 each halve (ceil)
        h, w = (h + 1) // 2, (w + 1) // 2
    return h, w


class SpatialSoftmax(nn.Module):
    """1x1 conv to K maps, softmax over positions, expected (x, y) in [-1, 1].

    Output is flattened as x0, y0, x1, y1, ... (robomimic's layout)."""

    def __init__(self, channels, h, w, num_kp, temperature):
        super().__init__()
        self.conv = nn.Conv2d(channels, num_kp, kernel_size=1)
        self.temperature = temperature
        pos_x, pos_y = np.meshgrid(np.linspace(-1.0, 1.0, w), np.linspace(-1.0, 1.0, h))
        self.register_buffer("pos_x", torch.from_numpy(pos_x.reshape(1, h * w)).float())
        self.register_buffer("pos_y", torch.from_numpy(pos_y.reshape(1, h * w)).float())

    def forward(self, x):
        f = self.conv(x)
        n, k = f.shape[0], f.shape[1]
        att = torch.softmax(f.reshape(n * k, -1) / self.temperature, dim=-1)
        ex = (att * self.pos_x).sum(dim=1, keepdim=True)
        ey = (att * self.pos_y).sum(dim=1, keepdim=True)
        return torch.cat([ex, ey], dim=1).reshape(n, 2 * k)


class CameraEncoder(nn.Module):
    def __init__(self, cfg: ModelConfig, crop_h, crop_w):
        super().__init__()
        self.trunk = resnet18_trunk()
        h, w = trunk_output_hw(crop_h, crop_w)
        self.keypoints = SpatialSoftmax(512, h, w, cfg.num_keypoints, cfg.keypoint_temperature)
        self.feature = None
        if cfg.keypoint_feature_dim:
            self.feature = nn.Linear(2 * cfg.num_keypoints, cfg.keypoint_feature_dim)

    def forward(self, x):
        z = self.keypoints(self.trunk(x))
        return torch.relu(self.feature(z)) if self.feature is not None else z


def preprocess_frames(frames, cam, scale, training, random_crop):
    """uint8 [N,H,W,3] raw frames -> float [N,3,h,w] network input.

    Optional resize to the model's size (cam.resize: bilinear with half-pixel
    centres and no antialiasing, or area averages; in float), crop (center at
    eval, random per frame in training when enabled), channel order from frame
    to model order, multiply by scale."""
    n, hh, ww, c = frames.shape
    if (hh, ww, c) != (cam.height, cam.width, 3):
        raise ValueError(f"camera {cam.name}: frames are {hh}x{ww}x{c}, "
                         f"config says {cam.height}x{cam.width}x3")
    if cam.resize:
        mode = "bilinear" if cam.resize["interpolation"] == "linear" else "area"
        x = frames.float().permute(0, 3, 1, 2)
        x = F.interpolate(x, size=cam.scaled_size, mode=mode,
                          **({"align_corners": False} if mode == "bilinear" else {}))
        frames = x.permute(0, 2, 3, 1)
        hh, ww = cam.scaled_size
    ch, cw = cam.crop_height, cam.crop_width
    if training and random_crop and (ch, cw) != (hh, ww):
        top = torch.randint(0, hh - ch + 1, (n,))
        left = torch.randint(0, ww - cw + 1, (n,))
        frames = torch.stack([frames[i, top[i]:top[i] + ch, left[i]:left[i] + cw]
                              for i in range(n)])
    else:
        top, left = cam.crop_offset
        frames = frames[:, top:top + ch, left:left + cw]
    x = frames.float()
    if cam.frame_channels != cam.model_channels:
        x = x.flip(-1)
    x = x * torch.tensor(scale, dtype=torch.float32)
    return x.permute(0, 3, 1, 2).contiguous()


class HydraPolicy(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = copy.deepcopy(cfg).validate()  # set_normalization edits it
        self.encoders = nn.ModuleList()
        for cam in cfg.cameras[:cfg.num_trunks]:
            self.encoders.append(CameraEncoder(cfg, cam.crop_height, cam.crop_width))
        if cfg.shared_trunk and len({(c.crop_height, c.crop_width) for c in cfg.cameras}) > 1:
            raise ValueError("a shared trunk needs the same crop size for every camera")
        self.lstm = nn.LSTM(cfg.input_dim, cfg.lstm_hidden, cfg.lstm_layers, batch_first=True)
        self.post_lstm = nn.Linear(cfg.lstm_hidden, cfg.post_lstm_dim) if cfg.post_lstm_dim else None
        e = cfg.embed_dim
        if cfg.action_head == "gmm":
            k, a = cfg.gmm_modes, cfg.action_dim
            self.action_trunk = mlp(e, cfg.action_hidden[:-1], cfg.action_hidden[-1]) \
                if cfg.action_hidden else nn.Identity()
            d = cfg.action_hidden[-1] if cfg.action_hidden else e
            self.gmm_mean = nn.Linear(d, k * a)
            self.gmm_scale = nn.Linear(d, k * a)
            self.gmm_logits = nn.Linear(d, k)
        else:
            self.action_net = mlp(e, cfg.action_hidden, cfg.action_dim)
        self.mode_net = mlp(e, cfg.mode_hidden, 2) if cfg.mode_hidden is not None else None
        self.sparse_net = None
        if cfg.sparse_hidden is not None:
            self.sparse_net = mlp(cfg.input_dim, cfg.sparse_hidden, cfg.waypoint_dim)
        self._register_normalization()

    def _register_normalization(self):
        """The config's maps as (offset, scale) buffer pairs (None: identity), not in the
        state_dict: the config is where they are stored."""
        cfg = self.cfg
        maps = {f"input_{i}": cfg.input_normalization.get(d.name)
                for i, d in enumerate(cfg.low_dim)}
        maps.update(action=cfg.action_normalization, waypoint=cfg.waypoint_normalization)
        for name, m in maps.items():
            for key in ("offset", "scale"):
                value = None if m is None else torch.tensor(m[key], dtype=torch.float32)
                self.register_buffer(f"{name}_{key}", value, persistent=False)

    def set_normalization(self, inputs=None, action=None, waypoint=None):
        """Sets maps in the config (each an (offset, scale) pair; inputs by low-dim name);
        the ones not given stay as they are."""
        cfg = self.cfg
        for name, (offset, scale) in (inputs or {}).items():
            cfg.input_normalization[name] = affine_map(offset, scale)
        if action is not None:
            cfg.action_normalization = affine_map(*action)
        if waypoint is not None:
            cfg.waypoint_normalization = affine_map(*waypoint)
        cfg.validate()
        device = next(self.parameters()).device
        self._register_normalization()
        self.to(device)

    def _unnormalize(self, y, name):
        offset, scale = getattr(self, name + "_offset"), getattr(self, name + "_scale")
        return y if offset is None else y * scale + offset

    def encode(self, obs):
        """obs: dict of [B,T,...] tensors -> x_t [B,T,input_dim]."""
        cfg = self.cfg
        feats = {}
        b = t = None
        for i, cam in enumerate(cfg.cameras):
            frames = obs[cam.name]
            b, t = frames.shape[:2]
            x = preprocess_frames(frames.reshape(b * t, *frames.shape[2:]), cam, cfg.image_scale,
                                  self.training, cfg.train_random_crop)
            enc = self.encoders[0 if cfg.shared_trunk else i]
            feats[cam.name] = enc(x).reshape(b, t, -1)
        for i, d in enumerate(cfg.low_dim):
            v = obs[d.name].float()
            if v.shape[-1] != d.dim:
                raise ValueError(f"low-dim {d.name}: last dim {v.shape[-1]}, config says {d.dim}")
            offset, scale = getattr(self, f"input_{i}_offset"), getattr(self, f"input_{i}_scale")
            feats[d.name] = v if offset is None else (v - offset) / scale
        return torch.cat([feats[n] for n in cfg.feature_order], dim=-1)

    def forward(self, obs, state=None):
        x = self.encode(obs)
        h, state = self.lstm(x, state)
        return self.heads(h, x), state

    def heads(self, h, x):
        """LSTM output h and step input x -> the output dict (everything after the LSTM)."""
        cfg = self.cfg
        e = self.post_lstm(h) if self.post_lstm is not None else h
        out = {}
        if cfg.action_head == "gmm":
            z = self.action_trunk(e)
            if cfg.action_hidden:
                z = torch.relu(z)
            k, a = cfg.gmm_modes, cfg.action_dim
            means = torch.tanh(self.gmm_mean(z)).reshape(*z.shape[:-1], k, a)
            logits = self.gmm_logits(z)
            out["gmm_means_normalized"] = means
            out["gmm_means"] = self._unnormalize(means, "action")
            out["gmm_scales"] = nn.functional.softplus(self.gmm_scale(z)).reshape_as(means) + 1e-4
            out["gmm_logits"] = logits
            best = logits.argmax(dim=-1)  # deterministic: mean of the highest-logit component
            pick = lambda m: torch.gather(
                m, -2, best[..., None, None].expand(*best.shape, 1, a)).squeeze(-2)
            out["action_normalized"] = pick(means)
            out["action"] = pick(out["gmm_means"])
        else:
            out["action_normalized"] = torch.tanh(self.action_net(e))
            out["action"] = self._unnormalize(out["action_normalized"], "action")
        if self.mode_net is not None:
            out["mode_logits"] = self.mode_net(e)
        if self.sparse_net is not None:
            wn = self.sparse_net(x)
            out["waypoint_normalized"] = wn
            w = self._unnormalize(wn, "waypoint")
            q = w[..., 3:7]
            q = q / (q.norm(dim=-1, keepdim=True) + 1e-8)
            out["waypoint"] = torch.cat([w[..., :3], q, w[..., 7:]], dim=-1)
        return out


class PolicyStepper:
    """Eval-time stepping: one tick at a time, LSTM state reset every N ticks."""

    def __init__(self, policy: HydraPolicy):
        self.policy = policy.eval()
        self.tick = 0
        self.state = None

    @torch.no_grad()
    def step(self, obs_tick):
        """obs_tick: dict of unbatched numpy/tensor inputs for one tick."""
        if self.tick % self.policy.cfg.reset_every == 0:
            self.state = None
        batched = {k: torch.as_tensor(np.asarray(v))[None, None] for k, v in obs_tick.items()}
        out, self.state = self.policy(batched, self.state)
        self.tick += 1
        return {k: v[0, 0].numpy() for k, v in out.items()}


def calibrate_batchnorm(policy: HydraPolicy, seed=0, batches=2):
    """Give a randomly initialised policy BatchNorm statistics like a trained one.

    Fresh torchvision BN layers hold mean 0 / var 1, which on 0..255 inputs
    makes activations explode; running a few random frames in train mode
    (cumulative averaging) yields well-scaled eval activations."""
    cfg = policy.cfg
    if not cfg.cameras:
        return policy
    g = torch.Generator().manual_seed(seed)
    return calibrate_batchnorm_on(
        policy, (random_observation(cfg, batch=4, steps=1, generator=g) for _ in range(batches)))


def calibrate_batchnorm_on(policy: HydraPolicy, batches):
    """BatchNorm running statistics as the cumulative average of train-mode
    forwards over `batches` (each {input: [B, T, ...] tensor}); eval mode after."""
    for m in policy.modules():
        if isinstance(m, nn.BatchNorm2d):
            m.reset_running_stats()
            m.momentum = None
    policy.train()
    with torch.no_grad():
        for obs in batches:
            policy.encode(obs)
    return policy.eval()


def random_observation(cfg: ModelConfig, batch, steps, generator):
    """Random raw inputs: uint8 frames at native size, proprio-like low-dim values."""
    obs = {}
    for cam in cfg.cameras:
        obs[cam.name] = torch.randint(0, 256, (batch, steps, cam.height, cam.width, 3),
                                      dtype=torch.uint8, generator=generator)
    for d in cfg.low_dim:
        obs[d.name] = torch.randn(batch, steps, d.dim, generator=generator) * 0.5
    return obs


def random_policy(cfg: ModelConfig, seed=0):
    """A seeded random policy with realistic BN statistics and waypoint normalization."""
    torch.manual_seed(seed)
    policy = HydraPolicy(cfg)
    for m in policy.modules():  # variance-preserving init so outputs depend on inputs
        if isinstance(m, nn.Linear):
            nn.init.kaiming_normal_(m.weight, nonlinearity="relu")
            nn.init.uniform_(m.bias, -0.1, 0.1)
    if policy.sparse_net is not None:
        g = torch.Generator().manual_seed(seed + 1)
        mean = torch.randn(cfg.waypoint_dim, generator=g) * 0.3
        std = torch.rand(cfg.waypoint_dim, generator=g) * 0.2 + 0.05
        policy.set_normalization(waypoint=(mean.numpy(), std.numpy()))
    return calibrate_batchnorm(policy, seed=seed)
