"""A HydraPolicy's modules under their blob names (exporter/tensor_names.py):
the one walk over the architecture that folding (policy -> tensors) and
loading a blob back into PyTorch (tensors -> policy) both follow."""
import torch.nn as nn

from exporter.tensor_names import BLOCK_CONVS, module

CONV_BN, KEYPOINTS, LINEAR, LSTM = "conv_bn", "keypoints", "linear", "lstm"


def _mlp(head, seq):
    linears = [m for m in seq if isinstance(m, nn.Linear)]
    return [(LINEAR, module("mlp", head=head, index=j), lin) for j, lin in enumerate(linears)]


def _trunk(trunk_index, trunk):
    out = [(CONV_BN, module("stem", trunk=trunk_index), (trunk[0], trunk[1]))]
    for stage in range(1, 5):
        for b, block in enumerate(trunk[3 + stage]):
            convs = {"conv1": (block.conv1, block.bn1), "conv2": (block.conv2, block.bn2),
                     "downsample": tuple(block.downsample) if block.downsample is not None else None}
            for conv in BLOCK_CONVS:
                if convs[conv] is not None:
                    name = module("block_conv", trunk=trunk_index, stage=stage, block=b, conv=conv)
                    out.append((CONV_BN, name, convs[conv]))
    return out


def policy_modules(policy):
    """[(kind, blob module name, torch module(s))] in blob order: CONV_BN
    (conv, bn), KEYPOINTS (the 1x1 keypoint conv), LINEAR (nn.Linear), LSTM
    (nn.LSTM, layer)."""
    cfg = policy.cfg
    out = []
    for i, enc in enumerate(policy.encoders):
        out += _trunk(i, enc.trunk)
        out.append((KEYPOINTS, module("keypoints", trunk=i), enc.keypoints.conv))
        if enc.feature is not None:
            out.append((LINEAR, module("feature", trunk=i), enc.feature))
    out += [(LSTM, module("lstm", layer=l), (policy.lstm, l)) for l in range(cfg.lstm_layers)]
    if policy.post_lstm is not None:
        out.append((LINEAR, module("post_lstm"), policy.post_lstm))
    if cfg.action_head == "gmm":
        if cfg.action_hidden:
            out += _mlp("action", policy.action_trunk)
        out += [(LINEAR, module("gmm_mean"), policy.gmm_mean),
                (LINEAR, module("gmm_logits"), policy.gmm_logits)]
    else:
        out += _mlp("action", policy.action_net)
    if policy.mode_net is not None:
        out += _mlp("mode", policy.mode_net)
    if policy.sparse_net is not None:
        out += _mlp("sparse", policy.sparse_net)
    return out


LSTM_PARTS = ("weight_ih", "weight_hh", "bias_ih", "bias_hh")  # PyTorch's, and the blob's suffixes
