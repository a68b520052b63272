"""A blob back into a PyTorch HydraPolicy (folded BatchNorm as identity-scale BN).

Used by the PyTorch benchmark peer so that both runtimes run the same bytes."""
import numpy as np
import torch
import torch.nn as nn

from exporter.legacy_layout import read_canonical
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


def _linear(lin, t, prefix):
    _set(lin.weight, t[prefix + ".weight"])
    _set(lin.bias, t[prefix + ".bias"])


def _mlp(seq, t, prefix):
    for j, lin in enumerate(m for m in seq if isinstance(m, nn.Linear)):
        _linear(lin, t, f"{prefix}.{j}")


def load_blob_policy(path):
    config, tensors, _ = read_canonical(path)
    t = {x.name: x.array for x in tensors}
    policy = HydraPolicy(ModelConfig.from_dict(config))
    cfg = policy.cfg
    for i, enc in enumerate(policy.encoders):
        p = f"encoder{i}.trunk"
        _conv_bn(enc.trunk[0], enc.trunk[1], t[p + ".conv1.weight"], t[p + ".conv1.bias"])
        for li in range(4):
            for bi, block in enumerate(enc.trunk[4 + li]):
                bp = f"{p}.layer{li + 1}.{bi}"
                _conv_bn(block.conv1, block.bn1, t[bp + ".conv1.weight"], t[bp + ".conv1.bias"])
                _conv_bn(block.conv2, block.bn2, t[bp + ".conv2.weight"], t[bp + ".conv2.bias"])
                if block.downsample is not None:
                    _conv_bn(block.downsample[0], block.downsample[1],
                             t[bp + ".downsample.weight"], t[bp + ".downsample.bias"])
        _set(enc.keypoints.conv.weight, t[f"encoder{i}.keypoints.weight"])
        _set(enc.keypoints.conv.bias, t[f"encoder{i}.keypoints.bias"])
        if enc.feature is not None:
            _linear(enc.feature, t, f"encoder{i}.feature")
    for l in range(cfg.lstm_layers):
        for part in ("weight_ih", "weight_hh", "bias_ih", "bias_hh"):
            _set(getattr(policy.lstm, f"{part}_l{l}"), t[f"lstm.{l}.{part}"])
    if policy.post_lstm is not None:
        _linear(policy.post_lstm, t, "post_lstm")
    if cfg.action_head == "gmm":
        if cfg.action_hidden:
            _mlp(policy.action_trunk, t, "action")
        _linear(policy.gmm_mean, t, "action.mean")
        _linear(policy.gmm_logits, t, "action.logits")
    else:
        _mlp(policy.action_net, t, "action")
    if policy.mode_net is not None:
        _mlp(policy.mode_net, t, "mode")
    if policy.sparse_net is not None:
        _mlp(policy.sparse_net, t, "sparse")
        if "waypoint.mean" in t:  # blobs written before the config held the waypoint's map
            policy.set_normalization(waypoint=(t["waypoint.mean"], t["waypoint.std"]))
    return policy.eval()
