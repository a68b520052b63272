"""The blob's tensor names: this table is the one source of every name the
exporter writes and the runtime reads. A tensor is a module name (a pattern
below, its {fields} filled in) plus a suffix. `python3 -m exporter.tensor_names`
writes the C++ twin, runtime/net/tensor_names.inc (a test keeps them equal).

Fields: trunk (encoder index), stage (ResNet stage 1-4), block (0, 1), conv
(BLOCK_CONVS), layer (LSTM layer), head (HEADS), index (an MLP's Linear)."""
import re
import sys

# (key, module pattern, precision group pattern or None: always f32)
MODULES = (
    ("stem", "encoder{trunk}.trunk.conv1", "stem"),
    ("block_conv", "encoder{trunk}.trunk.layer{stage}.{block}.{conv}", "layer{stage}"),
    ("keypoints", "encoder{trunk}.keypoints", None),
    ("feature", "encoder{trunk}.feature", "feature"),
    ("lstm", "lstm.{layer}", "lstm"),
    ("post_lstm", "post_lstm", "post_lstm"),
    ("mlp", "{head}.{index}", "{head}"),
    ("gmm_mean", "action.mean", "action"),
    ("gmm_logits", "action.logits", "action"),
    ("waypoint_stats", "waypoint", None),  # formats 1/2: the waypoint's .mean and .std
)
SUFFIXES = {"weight": ".weight", "bias": ".bias", "weight_ih": ".weight_ih",
            "weight_hh": ".weight_hh", "bias_ih": ".bias_ih", "bias_hh": ".bias_hh",
            "mean": ".mean", "std": ".std"}
# The suffixes of weight matrices: only these take a group's precision.
WEIGHT_SUFFIXES = ("weight", "weight_ih", "weight_hh")
BLOCK_CONVS = ("conv1", "conv2", "downsample")
HEADS = ("action", "mode", "sparse")
_FIELD_RE = {"stage": "[1-4]", "conv": "|".join(BLOCK_CONVS), "head": "|".join(HEADS)}

_PATTERN = {key: pattern for key, pattern, _ in MODULES}


def module(key, **fields):
    """The module name of `key` with its fields, e.g. module("lstm", layer=0) == "lstm.0"."""
    return _PATTERN[key].format(**fields)


def with_suffix(module_name, suffix):
    """A module's tensor: its name + the suffix named `suffix` (SUFFIXES)."""
    return module_name + SUFFIXES[suffix]


def _regex(pattern):
    """A module pattern as a regex with one named group per field."""
    out, pos = "", 0
    for m in re.finditer(r"\{(\w+)\}", pattern):
        out += re.escape(pattern[pos:m.start()])
        out += f"(?P<{m.group(1)}>{_FIELD_RE.get(m.group(1), r'[0-9]+')})"
        pos = m.end()
    return out + re.escape(pattern[pos:])


_WEIGHT_RE = "(" + "|".join(re.escape(SUFFIXES[s]) for s in WEIGHT_SUFFIXES) + ")"
_GROUPED = [(re.compile("^" + _regex(p) + _WEIGHT_RE + "$"), g) for _, p, g in MODULES if g]


def tensor_group(name):
    """The precision group of blob tensor `name`, or None (it stays f32)."""
    for regex, group in _GROUPED:
        m = regex.match(name)
        if m:
            return group.format(**m.groupdict())
    return None


def cpp_source():
    """runtime/net/tensor_names.inc, generated from this table."""
    def camel(key):
        return "k" + "".join(part.title() for part in key.split("_"))
    lines = ["// Generated from exporter/tensor_names.py by `python3 -m exporter.tensor_names`;",
             "// do not edit. Module name patterns ({field}s filled by TensorName), then the",
             "// suffixes a tensor adds to its module's name.",
             "namespace hydra::tensor_names {", ""]
    lines += [f'constexpr char {camel(k)}[] = "{p}";' for k, p, _ in MODULES]
    lines += [""] + [f'constexpr char {camel(k)}Suffix[] = "{v}";' for k, v in SUFFIXES.items()]
    lines += ["", "}  // namespace hydra::tensor_names", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.stdout.write(cpp_source())
