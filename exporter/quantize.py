"""Weight precision per tensor group for the blob.

Groups: the trunk's convs per ResNet stage (stem = conv1, layer1..layer4), the
keypoint feature Linear (robomimic), the LSTM, the post-LSTM Linear and each
head (action, mode, sparse = the waypoint's SparseNet). A group's precision
applies to its weight matrices; biases, the SpatialSoftmax keypoint
projection and the waypoint normalization always stay f32. KIND_OPTIONS is
the one table of which precisions each kind of group can take (the runtime
picks its kernel per tensor dtype, runtime/net/program_builder.cc).

Every weight stays in its canonical layout (convs [Cout, Cin, kh, kw]); the
runtime packs it for its kernels at load.

f16: IEEE half. Linear/LSTM: the runtime widens it inside its GEMV. Convs:
f16 compute, the input rounded to half and the products summed in half in
chunks (runtime/kernels/kernels.h);
fast only on aarch64 CPUs with FP16 arithmetic, elsewhere the runtime runs its
reference kernel, so the gate offers it only where the runtime reports that
CPU level (CPU_OPTIONS).

bf16 (convs only): the weights rounded to bfloat16 (nearest, ties to even);
bf16 compute, the input rounded to bf16 and each pair of products
accumulated in f32 as AVX512_BF16's VDPBF16PS does
(runtime/kernels/conv2d_bf16.h); fast only at the runtime's avx512bf16 CPU
level (CPU_OPTIONS), elsewhere its exact emulation runs (correct, slow).

int8: weights symmetric per output channel (row), zero point 0, scale =
max|w_row| / 127. Activations are quantized per tensor at run time by the
runtime (dynamic), so no calibration data is needed. An LSTM layer's
weight_ih and weight_hh share their row scales (the max over the joined row):
the runtime runs one GEMV over [x; h].

int7 (convs only): int8 with scale max|w_row| / 63, every |q| <= 63, so the
AVX2 direct conv's VPMADDUBSW pair sums cannot saturate (CPU_OPTIONS).

int16 (the stem only, of cameras without a resize): weights symmetric per
output channel, scale max|w_row| / 32767; the input is the frame's pixels
themselves (0..255, exact), so the int32 sums are exact and the only error
is the weights' rounding (runtime/kernels/conv2d_int16.h). As fast as bf16
on the stem (VPMADDWD), far more accurate.

--dtype presets: f32 everywhere; f16 = f16 Linear/LSTM, f32 convs; int8 =
int8 convs, f16 Linear/LSTM (int8 there adds error and saves little time:
the convs dominate an int8 tick). A precision spec
"stem=f32,layer1=int8,lstm=f16" (keys: groups or the kinds conv / linear)
overrides a preset."""
import numpy as np

from exporter.blob_format import Tensor, to_bf16, write_blob
from exporter.legacy_layout import read_canonical
from exporter.provenance import requantized_metadata
from exporter.tensor_names import tensor_group

# Each kind of group and the precisions its kernels run, slowest first.
KIND_OPTIONS = {
    "conv": ("f32", "f16", "int16", "bf16", "int8", "int7"),
    "linear": ("f32", "f16", "int8"),
}
# (kind, option) -> the runtime CPU levels (`hydra-rt bench --json` "cpu") where
# it is faster than f32; options not listed are faster everywhere. f16 convs
# run the reference kernel (correct, slow) off FP16 hardware, bf16 convs off
# AVX512_BF16 and aarch64 BF16 (armv86: untimed, no board here). int8 convs without
# an int8 dot product (AVX2, baseline) multiply at about the f32 direct rate,
# below the f32 Winograd convs: authors_real at 216x288 on AVX2 (Zen 3), one
# compare.py run, int8 1T 171 ms against fp32 95 ms. AVX-VNNI (avxvnni) runs them
# as direct convs: authors_real on a Zen 5 capped to avxvnni, `hydra-rt bench`
# 1T, int8 convs 30.0 ms a tick against fp32 64.9 ms.
CPU_OPTIONS = {("conv", "f16"): ("fp16", "armv86"),
               ("conv", "bf16"): ("avx512bf16", "armv86"),
               ("conv", "int8"): ("avxvnni", "avx512", "avx512vnni", "avx512bf16", "dotprod",
                                  "fp16", "armv86"),
               ("conv", "int7"): ("avx2", "avx512"),
               ("conv", "int16"): ("avx2", "avx512", "avxvnni", "avx512vnni", "avx512bf16")}
# Options only some groups take: int16 needs the camera's pixels as its input.
GROUP_ONLY = {"int16": ("stem",)}
# int7: int8 storage with |q| <= 63 per row (scale max|w| / 63), for the AVX2
# direct conv's VPMADDUBSW (exact only while its pair sums cannot saturate);
# offered where there is no int8 dot product. Elsewhere int7 weights run the
# int8 kernels (correct; int8 is as fast and more accurate there).
INT_MAX = {"int8": 127, "int7": 63, "int16": 32767}


def fast_options(kind, cpu):
    """KIND_OPTIONS[kind] without the options that are slow on runtime CPU level `cpu`."""
    return tuple(o for o in KIND_OPTIONS[kind] if cpu in CPU_OPTIONS.get((kind, o), (cpu,)))


def camera_pixels(config):
    """Whether every camera's crop is its frame's pixels (no resize): int16 needs them."""
    return all(not c.get("resize") for c in config.get("cameras", []))


def group_options(group, cpu, config):
    """fast_options of the group's kind that this group of this model (config dict) takes."""
    return tuple(o for o in fast_options(GROUPS[group], cpu)
                 if group in GROUP_ONLY.get(o, (group,))
                 and (o != "int16" or camera_pixels(config)))


def check_precision(config, precision):
    """ValueError when {group: precision} cannot run on this model (config dict)."""
    if precision.get("stem") == "int16" and not camera_pixels(config):
        raise ValueError("precision: stem=int16 needs each camera's own pixels, but a camera "
                         "resizes its frames (camera_sizes); use bf16 or f32 for the stem")
GROUPS = {"stem": "conv", "layer1": "conv", "layer2": "conv", "layer3": "conv",
          "layer4": "conv", "feature": "linear", "lstm": "linear", "post_lstm": "linear",
          "action": "linear", "mode": "linear", "sparse": "linear"}
PRESETS = {"f32": {"conv": "f32", "linear": "f32"}, "f16": {"conv": "f32", "linear": "f16"},
           "int8": {"conv": "int8", "linear": "f16"}}
DTYPES = tuple(PRESETS)

def model_groups(tensors):
    """The groups that hold tensors of this model, in GROUPS order."""
    present = {tensor_group(n) for n in tensors}
    return [g for g in GROUPS if g in present]


def resolve_precision(tensors, dtype="f32", spec=""):
    """{group: precision} for every group of `tensors`: the `dtype` preset
    overridden by `spec` ("key=precision,..."); ValueError names what is wrong."""
    if dtype not in PRESETS:
        raise ValueError(f"dtype must be one of {DTYPES}, got {dtype!r}")
    groups = model_groups(tensors)
    precision = {g: PRESETS[dtype][GROUPS[g]] for g in groups}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        key, _, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if key in KIND_OPTIONS:
            targets = [g for g in groups if GROUPS[g] == key]
        elif key in GROUPS:
            if key not in groups:
                raise ValueError(f"precision: this policy has no '{key}' group "
                                 f"(its groups: {', '.join(groups)})")
            targets = [key]
        else:
            raise ValueError(f"precision: unknown group '{key}' (groups: {', '.join(GROUPS)}; "
                             f"kinds: {', '.join(KIND_OPTIONS)})")
        for g in targets:
            if value not in KIND_OPTIONS[GROUPS[g]]:
                raise ValueError(f"precision: {g} ({GROUPS[g]}) takes "
                                 f"{' / '.join(KIND_OPTIONS[GROUPS[g]])}, not '{value}'")
            if g not in GROUP_ONLY.get(value, (g,)):
                raise ValueError(f"precision: {value} is for {' / '.join(GROUP_ONLY[value])} "
                                 f"only (its input is the camera's pixels), not {g}")
            precision[g] = value
    return precision


def _row_peak(array):
    return np.abs(array.reshape(array.shape[0], -1).astype(np.float64)).max(axis=1)


def quantize_per_row(array, peak=None, qmax=127):
    """float array [rows, ...] -> (int8 array in [-qmax, qmax] (int16 past 127), float32 scales
    [rows]); `peak`: the rows' max |w| when it spans more than `array` (an
    LSTM's two halves)."""
    rows = array.reshape(array.shape[0], -1).astype(np.float64)
    peak = _row_peak(array) if peak is None else peak
    scales = np.where(peak > 0, peak / qmax, 1.0)
    q = np.clip(np.rint(rows / scales[:, None]), -qmax, qmax).astype(
        np.int8 if qmax <= 127 else np.int16)
    return q.reshape(array.shape), scales.astype(np.float32)


def _lstm_partner(name):
    """lstm.L.weight_ih <-> lstm.L.weight_hh; None for any other tensor."""
    for a, b in (("_ih", "_hh"), ("_hh", "_ih")):
        if name.startswith("lstm.") and name.endswith(".weight" + a):
            return name[:-len(a)] + b
    return None


def _encode(name, arr, option, tensors):
    if option == "f32":
        return Tensor(name, arr)
    if option == "f16":
        return Tensor(name, arr.astype(np.float16))
    if option == "bf16":
        return Tensor(name, to_bf16(arr))
    partner = _lstm_partner(name)
    peak = None if partner is None else np.maximum(_row_peak(arr), _row_peak(tensors[partner]))
    q, scales = quantize_per_row(arr, peak, INT_MAX[option])
    return Tensor(name, q, scales=scales, axis=0)


def blob_tensors(tensors, precision):
    """{name: float32 array} -> [Tensor], each weight in its group's precision
    ({group: precision}, from resolve_precision)."""
    out = []
    for name, arr in tensors.items():
        group = tensor_group(name)
        out.append(_encode(name, arr, precision[group] if group else "f32", tensors))
    return out


def quantize_blob(src, dst, dtype="int8", spec=""):
    """Rewrites an f32 blob with the `dtype` preset (+ spec) weights (same config
    and tensors; the source's provenance with the new precision, no accuracy table)."""
    config, canonical, metadata = read_canonical(src)
    if any(t.array.dtype != np.float32 for t in canonical):
        raise ValueError(f"{src}: already quantized")
    tensors = {t.name: np.array(t.array) for t in canonical}
    precision = resolve_precision(tensors, dtype, spec)
    check_precision(config, precision)
    return write_blob(dst, config, blob_tensors(tensors, precision),
                      requantized_metadata(metadata, precision))
