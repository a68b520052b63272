"""Weight quantization for the blob.

f16: every Linear / LSTM matrix stored as IEEE half (convs and everything
else stay f32); the runtime widens them inside its GEMV.

int8: weights symmetric per output channel (row), zero point 0, scale =
max|w_row| / 127, for every conv and every Linear / LSTM matrix; the
SpatialSoftmax keypoint projection, biases and normalization statistics stay
f32. Activations are
quantized per tensor at run time by the runtime (dynamic), so no calibration
data is needed.

f32 conv weights are blocked by 16 output channels (exporter/conv_layout.py);
int8 conv weights are stored output-channel-major with the input channel
fastest, [Cout, kh, kw, Cin4], Cin4 = Cin rounded up to 4 with zero weights
(the first conv's 3 colours become 4), so groups of 4 depth bytes are 4
channels of one pixel (the runtime's VNNI im2col reads them as one word)."""
import numpy as np

from exporter.blob_format import Tensor, read_blob, write_blob
from exporter.conv_layout import block_conv_weight, unblock_conv_weight

DTYPES = ("f32", "f16", "int8")


def quantizable(name):
    if not name.endswith(".weight"):
        return False
    if ".keypoints." in name:
        return False
    return True


def quantize_per_row(array):
    """float array [rows, ...] -> (int8 array, float32 scales [rows])."""
    rows = array.reshape(array.shape[0], -1).astype(np.float64)
    peak = np.abs(rows).max(axis=1)
    scales = np.where(peak > 0, peak / 127.0, 1.0)
    q = np.clip(np.rint(rows / scales[:, None]), -127, 127).astype(np.int8)
    return q.reshape(array.shape), scales.astype(np.float32)


def blob_tensors(tensors, dtype="f32"):
    """{name: float32 array} -> [Tensor] in the requested weight dtype."""
    if dtype not in DTYPES:
        raise ValueError(f"dtype must be one of {DTYPES}, got {dtype!r}")
    out = []
    for name, arr in tensors.items():
        if dtype == "f16" and quantizable(name) and arr.ndim == 2:
            out.append(Tensor(name, arr.astype(np.float16)))
        elif dtype == "int8" and quantizable(name):
            if arr.ndim == 4:  # [Cout, Cin, kh, kw] -> [Cout, kh, kw, Cin4]
                pad = -arr.shape[1] % 4
                arr = np.ascontiguousarray(
                    np.pad(arr, ((0, 0), (0, pad), (0, 0), (0, 0))).transpose(0, 2, 3, 1))
            q, scales = quantize_per_row(arr)
            out.append(Tensor(name, q, scales=scales, axis=0))
        elif arr.ndim == 4:  # an f32 conv weight: the runtime's blocked layout
            out.append(Tensor(name, block_conv_weight(arr)))
        else:
            out.append(Tensor(name, arr))
    return out


def quantize_blob(src, dst, dtype="int8"):
    """Rewrites an f32 blob with `dtype` weights (same config and tensors)."""
    config, tensors = read_blob(src)
    if any(a.dtype != np.float32 for a in tensors.values()):
        raise ValueError(f"{src}: already quantized")
    floats = {k: unblock_conv_weight(v) if v.ndim == 4 else np.array(v) for k, v in tensors.items()}
    return write_blob(dst, config, blob_tensors(floats, dtype))
