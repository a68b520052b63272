"""Format 1 / 2 blobs as the exporter wrote them before canonical layouts
(for tests: the runtime must keep reading them). Tensors go through the
current quantizer, then into the old layouts: f32 / f16 convs blocked by 16
output channels [Cout/16, k, k, Cin*16], int8 convs [Cout, k, k, Cin4] with
zero padding channels, each LSTM layer as one [W_ih | W_hh] matrix with one
summed bias."""
import numpy as np

from exporter.blob_format import Tensor, write_blob
from exporter.fold import policy_tensors
from exporter.legacy_layout import BLOCK
from exporter.quantize import blob_tensors, resolve_precision


def block_conv_weight(w):
    """[Cout, Cin, k, k] -> [Cout/16, k, k, Cin * 16]."""
    cout, cin, kh, kw = w.shape
    blocked = w.reshape(cout // BLOCK, BLOCK, cin, kh, kw).transpose(0, 3, 4, 2, 1)
    return np.ascontiguousarray(blocked.reshape(cout // BLOCK, kh, kw, cin * BLOCK))


def _old_conv(t):
    a = t.array
    if a.dtype == np.int8:  # [Cout, Cin, k, k] -> [Cout, k, k, Cin4]
        a = np.pad(a, ((0, 0), (0, -a.shape[1] % 4), (0, 0), (0, 0))).transpose(0, 2, 3, 1)
        return Tensor(t.name, np.ascontiguousarray(a), t.scales, t.axis)
    return Tensor(t.name, block_conv_weight(a))


def old_layout_tensors(tensors):
    """[Tensor] in canonical layouts -> the same weights in the old ones."""
    by_name = {t.name: t for t in tensors}
    out = []
    for t in tensors:
        if t.name.startswith("lstm.") and t.name.endswith((".weight_hh", ".bias_ih")):
            continue
        if t.name.startswith("lstm.") and t.name.endswith(".weight_ih"):
            hh = by_name[t.name[:-3] + "_hh"]
            out.append(Tensor(t.name[:-3], np.concatenate([t.array, hh.array], axis=1),
                              t.scales, t.axis))
        elif t.name.startswith("lstm.") and t.name.endswith(".bias_hh"):
            ih = by_name[t.name[:-3] + "_ih"]
            summed = ih.array.astype(np.float64) + t.array.astype(np.float64)
            out.append(Tensor(t.name[:-8] + ".bias", summed.astype(np.float32)))
        elif ".trunk." in t.name and t.array.ndim == 4:
            out.append(_old_conv(t))
        else:
            out.append(t)
    return out


def write_old_blob(policy, path, version=1, dtype="f32", precision="", metadata=None):
    """`policy` as a format `version` (1 or 2) blob."""
    tensors = policy_tensors(policy.eval())
    stored = blob_tensors(tensors, resolve_precision(tensors, dtype, precision))
    write_blob(path, policy.cfg.to_dict(), old_layout_tensors(stored), metadata)
    with open(path, "r+b") as f:  # the header is outside the checksum
        f.seek(8)
        f.write(np.uint32(version).tobytes())
        f.seek(28)
        f.write(np.uint32(0).tobytes())  # no canonical-layout flag
