"""Policy modules -> the blob's named fp32 tensors in canonical layouts (BatchNorm
folded into convs, [Cout, Cin, kh, kw])."""
import numpy as np
import torch.nn as nn

from exporter.policy_modules import CONV_BN, KEYPOINTS, LINEAR, LSTM_PARTS, policy_modules
from exporter.tensor_names import with_suffix as tensor_name
from models.policy import HydraPolicy


def fold_conv_bn(conv: nn.Conv2d, bn: nn.BatchNorm2d):
    """conv followed by eval-mode BN -> (weight, bias), computed in float64."""
    w = conv.weight.detach().double().numpy()
    b = conv.bias.detach().double().numpy() if conv.bias is not None else np.zeros(w.shape[0])
    g = bn.weight.detach().double().numpy()
    beta = bn.bias.detach().double().numpy()
    mean = bn.running_mean.detach().double().numpy()
    var = bn.running_var.detach().double().numpy()
    s = g / np.sqrt(var + bn.eps)
    return (w * s[:, None, None, None]).astype(np.float32), ((b - mean) * s + beta).astype(np.float32)


def _array(param):
    return param.detach().float().numpy()


def policy_tensors(policy: HydraPolicy):
    """All runtime tensors of a policy, by canonical blob name, as float32 arrays."""
    out = {}
    for kind, name, m in policy_modules(policy):
        if kind == CONV_BN:
            out[tensor_name(name, "weight")], out[tensor_name(name, "bias")] = fold_conv_bn(*m)
        elif kind == KEYPOINTS:
            out[tensor_name(name, "weight")] = _array(m.weight).reshape(m.out_channels, -1)
            out[tensor_name(name, "bias")] = _array(m.bias)
        elif kind == LINEAR:
            out[tensor_name(name, "weight")] = _array(m.weight)
            out[tensor_name(name, "bias")] = _array(m.bias)
        else:  # LSTM, as PyTorch holds it; the runtime joins the two at load
            lstm, layer = m
            for part in LSTM_PARTS:
                out[tensor_name(name, part)] = _array(getattr(lstm, f"{part}_l{layer}"))
    return out
