"""Blobs of format versions 1 and 2 stored the runtime's old kernel layouts;
read_canonical turns any blob's tensors into the canonical ones version 3
stores (exporter/blob_format.py), so tools read old blobs like new ones:

- f32 / f16 convs were blocked by 16 output channels, input channel next:
  [Cout/16, k, k, Cin * 16];
- int8 convs were [Cout, k, k, Cin4], the input channels padded with zeros
  to a multiple of 4 (the stem's 3 colours became 4);
- each LSTM layer was one matrix lstm.L.weight [4H, in + H] = [W_ih | W_hh]
  with lstm.L.bias = b_ih + b_hh (an int8 one with one scale per gate row).
The runtime reads them the same way (runtime/net/legacy_tensors.cc)."""
import re

import numpy as np

from exporter.blob_format import Tensor, read_blob_file

BLOCK = 16
LEGACY_VERSIONS = (1, 2)
_CONV = re.compile(r"^encoder\d+\.trunk\..*\.weight$")
_LSTM = re.compile(r"^lstm\.(\d+)\.(weight|bias)$")


def unblock_conv_weight(b):
    """[Cout/16, k, k, Cin * 16] -> [Cout, Cin, k, k]."""
    blocks, kh, kw, depth = b.shape
    five = np.asarray(b).reshape(blocks, kh, kw, depth // BLOCK, BLOCK)
    return np.ascontiguousarray(five.transpose(0, 4, 3, 1, 2).reshape(blocks * BLOCK, depth // BLOCK,
                                                                       kh, kw))


def unpad_int8_conv_weight(name, q):
    """[Cout, k, k, Cin4] -> [Cout, Cin, k, k] (the stem keeps its 3 colours)."""
    cin = 3 if name.endswith(".trunk.conv1.weight") else q.shape[3]
    return np.ascontiguousarray(np.asarray(q)[:, :, :, :cin].transpose(0, 3, 1, 2))


def _canonical_conv(t):
    if t.array.dtype == np.int8:
        return Tensor(t.name, unpad_int8_conv_weight(t.name, t.array), t.scales, t.axis)
    return Tensor(t.name, unblock_conv_weight(t.array))


def _canonical_lstm(t, layer, part, hidden):
    """lstm.L.weight -> weight_ih + weight_hh (same row scales); lstm.L.bias ->
    bias_ih = the sum, bias_hh = 0 (their f64 sum rounds back to it exactly)."""
    p = f"lstm.{layer}."
    if part == "bias":
        return [Tensor(p + "bias_ih", t.array), Tensor(p + "bias_hh", np.zeros_like(t.array))]
    n_in = t.array.shape[1] - hidden
    return [Tensor(p + "weight_ih", t.array[:, :n_in], t.scales, t.axis),
            Tensor(p + "weight_hh", t.array[:, n_in:], t.scales, t.axis)]


def canonical_tensors(config, tensors, version):
    """[Tensor] of a blob of format `version` -> [Tensor] in canonical layouts."""
    if version not in LEGACY_VERSIONS:
        return list(tensors)
    out = []
    for t in tensors:
        lstm = _LSTM.match(t.name)
        if lstm:
            out += _canonical_lstm(t, int(lstm.group(1)), lstm.group(2), config["lstm_hidden"])
        elif _CONV.match(t.name) and t.array.ndim == 4:
            out.append(_canonical_conv(t))
        else:
            out.append(t)
    return out


def read_canonical(path):
    """(config, [Tensor] in canonical layouts, metadata or None) of any blob version."""
    config, tensors, metadata, version = read_blob_file(path)
    return config, canonical_tensors(config, tensors, version), metadata
