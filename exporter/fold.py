"""Policy modules -> the blob's named fp32 tensors in canonical layouts (BatchNorm
folded into convs, [Cout, Cin, kh, kw])."""
import numpy as np
import torch.nn as nn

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


def _linear(prefix, lin: nn.Linear, out):
    out[prefix + ".weight"] = lin.weight.detach().float().numpy()
    out[prefix + ".bias"] = lin.bias.detach().float().numpy()


def _mlp(prefix, seq: nn.Sequential, out):
    linears = [m for m in seq if isinstance(m, nn.Linear)]
    for j, lin in enumerate(linears):
        _linear(f"{prefix}.{j}", lin, out)


def _trunk(prefix, trunk: nn.Sequential, out):
    conv1, bn1 = trunk[0], trunk[1]
    out[prefix + ".conv1.weight"], out[prefix + ".conv1.bias"] = fold_conv_bn(conv1, bn1)
    for li in range(4):
        for bi, block in enumerate(trunk[4 + li]):
            p = f"{prefix}.layer{li + 1}.{bi}"
            out[p + ".conv1.weight"], out[p + ".conv1.bias"] = fold_conv_bn(block.conv1, block.bn1)
            out[p + ".conv2.weight"], out[p + ".conv2.bias"] = fold_conv_bn(block.conv2, block.bn2)
            if block.downsample is not None:
                w, b = fold_conv_bn(block.downsample[0], block.downsample[1])
                out[p + ".downsample.weight"], out[p + ".downsample.bias"] = w, b


def policy_tensors(policy: HydraPolicy):
    """All runtime tensors of a policy, by canonical blob name, as float32 arrays."""
    cfg = policy.cfg
    out = {}
    for i, enc in enumerate(policy.encoders):
        p = f"encoder{i}"
        _trunk(p + ".trunk", enc.trunk, out)
        kp = enc.keypoints.conv
        out[p + ".keypoints.weight"] = kp.weight.detach().float().numpy().reshape(kp.out_channels, -1)
        out[p + ".keypoints.bias"] = kp.bias.detach().float().numpy()
        if enc.feature is not None:
            _linear(p + ".feature", enc.feature, out)
    for l in range(cfg.lstm_layers):  # as PyTorch holds it; the runtime joins the two at load
        for part in ("weight_ih", "weight_hh", "bias_ih", "bias_hh"):
            out[f"lstm.{l}.{part}"] = getattr(policy.lstm, f"{part}_l{l}").detach().float().numpy()
    if policy.post_lstm is not None:
        _linear("post_lstm", policy.post_lstm, out)
    if cfg.action_head == "gmm":
        if cfg.action_hidden:
            _mlp("action", policy.action_trunk, out)
        _linear("action.mean", policy.gmm_mean, out)
        _linear("action.logits", policy.gmm_logits, out)
    else:
        _mlp("action", policy.action_net, out)
    if policy.mode_net is not None:
        _mlp("mode", policy.mode_net, out)
    if policy.sparse_net is not None:
        _mlp("sparse", policy.sparse_net, out)
    return out
