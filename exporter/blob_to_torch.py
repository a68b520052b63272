"""A blob back into a PyTorch HydraPolicy (folded BatchNorm as identity-scale BN).

Used by the PyTorch benchmark peer so that both runtimes run the same bytes."""
import numpy as np
import torch

from exporter.legacy_layout import read_canonical
from exporter.policy_modules import CONV_BN, KEYPOINTS, LINEAR, LSTM_PARTS, policy_modules
from exporter.tensor_names import module
from exporter.tensor_names import with_suffix as tensor_name
from models.config import ModelConfig
from models.policy import HydraPolicy


def _set(param, array):
    param.data.copy_(torch.from_numpy(np.array(array, dtype=np.float32)).reshape(param.shape))


def _conv_bn(conv, bn, weight, bias):
    _set(conv.weight, weight)
    bn.weight.data.fill_(1.0)
    _set(bn.bias, bias)
    bn.running_mean.zero_()
    bn.running_var.fill_(1.0 - bn.eps)  # sqrt(var + eps) == 1


def load_blob_policy(path):
    config, tensors, _ = read_canonical(path)
    t = {x.name: x.array for x in tensors}
    policy = HydraPolicy(ModelConfig.from_dict(config))
    for kind, name, m in policy_modules(policy):
        if kind == CONV_BN:
            _conv_bn(*m, t[tensor_name(name, "weight")], t[tensor_name(name, "bias")])
        elif kind in (KEYPOINTS, LINEAR):
            _set(m.weight, t[tensor_name(name, "weight")])
            _set(m.bias, t[tensor_name(name, "bias")])
        else:
            lstm, layer = m
            for part in LSTM_PARTS:
                _set(getattr(lstm, f"{part}_l{layer}"), t[tensor_name(name, part)])
    stats = module("waypoint_stats")
    if policy.sparse_net is not None and tensor_name(stats, "mean") in t:
        # blobs written before the config held the waypoint's map
        policy.set_normalization(waypoint=(t[tensor_name(stats, "mean")],
                                           t[tensor_name(stats, "std")]))
    return policy.eval()
