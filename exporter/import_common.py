"""Shared pieces of the checkpoint importers: key checking and weight copying."""
import numpy as np
import torch
import torch.nn as nn

from models.policy import trunk_output_hw


def check_keys(state, expected, what):
    """One ValueError listing every missing, unexpected and mis-shaped key.

    state: {name: tensor}; expected: {name: shape tuple}."""
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    misshaped = [f"{k}: {list(state[k].shape)}, expected {list(expected[k])}"
                 for k in expected if k in state and tuple(state[k].shape) != tuple(expected[k])]
    if missing or unexpected or misshaped:
        lines = [f"{what} does not match the expected layout:"]
        lines += [f"  missing key {k}" for k in missing]
        lines += [f"  unexpected key {k}" for k in unexpected]
        lines += [f"  mis-shaped key {m}" for m in misshaped]
        raise ValueError("\n".join(lines))


def prefixed_shapes(prefix, module: nn.Module):
    """Shapes of a module's state_dict entries under an upstream prefix."""
    return {prefix + k: tuple(v.shape) for k, v in module.state_dict().items()}


def load_module(module: nn.Module, state, prefix):
    """Copy every state_dict entry of `module` from state[prefix + name]."""
    module.load_state_dict({k: state[prefix + k] for k in module.state_dict()})


def spatial_softmax_shapes(prefix, channels, num_kp, crop_h, crop_w):
    """Upstream SpatialSoftmax entries: 1x1 conv, pos grid over the trunk output, temperature."""
    h, w = trunk_output_hw(crop_h, crop_w)
    return {prefix + "nets.weight": (num_kp, channels, 1, 1), prefix + "nets.bias": (num_kp,),
            prefix + "pos_x": (1, h * w), prefix + "pos_y": (1, h * w),
            prefix + "temperature": (1,)}


def check_position_grid(state, prefix, crop_h, crop_w):
    """The stored pos_x/pos_y must be the grid of the trunk output of a crop_h x crop_w input."""
    h, w = trunk_output_hw(crop_h, crop_w)
    gx, gy = np.meshgrid(np.linspace(-1.0, 1.0, w), np.linspace(-1.0, 1.0, h))
    for name, grid in (("pos_x", gx), ("pos_y", gy)):
        got = state[prefix + name].double().numpy().reshape(-1)
        if not np.allclose(got, grid.reshape(-1), atol=1e-6):
            raise ValueError(f"{prefix}{name} is not the {h}x{w} position grid that a "
                             f"{crop_h}x{crop_w} crop gives after ResNet-18; "
                             f"the image or crop size does not match the checkpoint")


def temperature(state, key):
    t = float(state[key].reshape(-1)[0])
    if not t > 0:
        raise ValueError(f"{key} = {t}: SpatialSoftmax temperature must be positive")
    return t


def cpu_state(state):
    """Detached CPU tensors of a loaded state_dict."""
    return {k: v.detach().cpu() if isinstance(v, torch.Tensor) else torch.as_tensor(v)
            for k, v in state.items()}
