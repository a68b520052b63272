"""Export a HYDRA policy to a hydra-rt blob (+ a parity reference file).

  python3 -m exporter.export --preset authors_84 --seed 0 --out m.hblob --reference m.href
  python3 -m exporter.export --checkpoint policy.pt --out m.hblob --reference m.href
  python3 -m exporter.export --from robomimic model.pth --out m.hblob --reference m.href
  python3 -m exporter.export --from muse model.pt --facts facts.json --out m.hblob \
      --reference m.href --observations episode.npz

  python3 -m exporter.export --checkpoint policy.pt --dtype auto --observations episode.npz \
      --out m.hblob [--bound action=1e-2,waypoint=2e-2] [--held-out other.npz,...]

--observations: an npz of obs/<key> arrays [T, ...] (uint8 HxWx3 frames at the
native size, float low-dim) recorded instead of random inputs; with --dtype
auto also the episode the accuracy gate (exporter/gate.py) measures on.
"""
import argparse
import sys

import numpy as np
import torch

from exporter.accuracy import DEFAULT_BOUNDS
from exporter.blob_format import write_blob
from exporter.fold import policy_tensors
from exporter.gate import choose, describe, parse_bounds, print_document
from exporter.import_muse import import_muse
from exporter.import_robomimic import import_robomimic
from exporter.observations import load_observations
from exporter.provenance import metadata_document, provenance
from exporter.quantize import DTYPES, blob_tensors, check_precision, resolve_precision
from exporter.reference import random_inputs, write_reference
from exporter.runtime_cli import HydraRtError, check_threads, hydra_rt_path
from models.checkpoint import TRUST_FLAG, read_policy_checkpoint
from models.config import ModelConfig
from models.errors import error_message
from models.policy import HydraPolicy, random_policy


def export_policy(policy: HydraPolicy, blob_path, reference_path=None, observations=None,
                  ticks=24, seed=0, source=None, dtype="f32", precision="", accuracy=None,
                  origin=("python", None)):
    """Write the blob (weights per group: the `dtype` preset f32, f16 or int8
    overridden by the `precision` spec, see exporter/quantize.py) with its
    metadata (exporter/provenance.py): `origin` (family, checkpoint path or
    None) and `accuracy`, the gate's table;
    with reference_path also record a reference of the float PyTorch policy
    over `observations` ({input: [T, ...] numpy}, described by `source`) or
    over `ticks` seeded random ticks."""
    policy = policy.eval()
    tensors = policy_tensors(policy)
    for name, arr in tensors.items():
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"tensor {name} holds NaN or Inf; refusing to export")
    groups = resolve_precision(tensors, dtype, precision)
    check_precision(policy.cfg.to_dict(), groups)
    metadata = metadata_document(provenance(origin[0], groups, checkpoint=origin[1]), accuracy)
    size = write_blob(blob_path, policy.cfg.to_dict(), blob_tensors(tensors, groups), metadata)
    ref = None
    if reference_path is not None:
        if observations is None:
            source = f"random inputs, seed {seed}"
            observations = random_inputs(policy.cfg, ticks, seed)
        source = source or "observations"
        ref = write_reference(reference_path, policy, observations, source)
    return size, ref


def _parser():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--preset", help="seeded random policy of a preset layout: "
                     "authors_84, authors_128, authors_real, robomimic_bc_rnn, low_dim")
    src.add_argument("--config", help="model config JSON -> seeded random policy")
    src.add_argument("--checkpoint", help="checkpoint written by training (models/checkpoint.py)")
    src.add_argument("--from", dest="source", nargs=2, metavar=("FAMILY", "CKPT"),
                     help="import a checkpoint: robomimic CKPT.pth or muse MODEL.pt")
    ap.add_argument("--facts", help="muse: JSON with cameras, low_dim, flush_horizon "
                    "(see exporter/import_muse.py)")
    ap.add_argument(TRUST_FLAG, dest="trust_checkpoint", action="store_true",
                    help="unpickle the checkpoint even if it names types other than weights: "
                    "this runs any code in it; only for files you trust")
    ap.add_argument("--observations", help="record the reference over this npz (obs/<key>)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True, help="blob path")
    ap.add_argument("--reference", help="also record a parity reference file here")
    ap.add_argument("--ticks", type=int, default=24, help="reference ticks (default 24)")
    ap.add_argument("--dtype", choices=DTYPES + ("auto",), default="f32",
                    help="weight precision preset: f32; f16 (Linear/LSTM matrices); int8 "
                    "(int8 convs: per-channel weights, dynamic activations; f16 Linear/LSTM); "
                    "or auto: the fastest mix that passes the accuracy gate on --observations")
    ap.add_argument("--precision", default="",
                    help="per-group override of the preset, e.g. stem=f32,layer1=int8,lstm=f16 "
                    "(groups stem, layer1..4, feature, lstm, post_lstm, action, mode, sparse; "
                    "kinds conv, linear); see exporter/quantize.py")
    ap.add_argument("--bound", help="auto: max abs error per output, default " +
                    ",".join(f"{k}={v:g}" for k, v in DEFAULT_BOUNDS.items()))
    ap.add_argument("--hydra-rt", default=hydra_rt_path(),
                    help="auto: the hydra-rt binary that measures candidates "
                    "(default $HYDRA_RT, else $HYDRA_BUILD_DIR or build/)")
    ap.add_argument("--camera-size", metavar="NAME=HxW[:linear|area],...",
                    help="the robot's camera NAME gives HxW frames: record a resize to the "
                    "model's frame size in the config (bilinear by default; area for integer "
                    "downscales)")
    ap.add_argument("--threads", type=int,
                    help="auto: policy threads to time the pick and fp32 on, as deployed "
                    "(default 1)")
    ap.add_argument("--held-out", metavar="EPISODE.npz,...",
                    help="auto: episodes held out of the gate's search; the pick must keep "
                    "every decision on them too (default: the last third of --observations)")
    return ap


def _check_auto_options(ap, args):
    """The options that only --dtype auto takes, and what it needs."""
    auto = args.dtype == "auto"
    if auto and not args.observations:
        ap.error("--dtype auto needs --observations EPISODE.npz (the gate measures on it)")
    if auto and args.precision:
        ap.error("--precision and --dtype auto exclude each other")
    for flag, value in (("--bound", args.bound), ("--threads", args.threads),
                        ("--held-out", args.held_out)):
        if value is not None and not auto:
            ap.error(f"{flag} needs --dtype auto")
    if args.threads is not None:
        try:
            check_threads(args.threads)
        except ValueError as e:
            ap.error(str(e))
    if args.ticks < 1:
        ap.error("--ticks must be >= 1")


def _export(policy, args, observations, bounds):
    """Gates (--dtype auto) and writes the blob and reference; returns export_policy's."""
    dtype, precision, accuracy = args.dtype, args.precision, None
    if args.dtype == "auto":
        held_out = [e for e in (args.held_out or "").split(",") if e]
        chosen, accuracy, reasons = choose(policy, args.observations, bounds, args.hydra_rt,
                                           threads=args.threads or 1, held_out=held_out)
        dtype, precision = "f32", describe(chosen)
        print_document(accuracy, reasons)
    return export_policy(policy, args.out, args.reference, observations=observations,
                         ticks=args.ticks, seed=args.seed,
                         source=args.observations and f"observations {args.observations}",
                         dtype=dtype, precision=precision, accuracy=accuracy,
                         origin=_origin(args))


def main(argv=None):
    ap = _parser()
    args = ap.parse_args(argv)
    _check_auto_options(ap, args)
    auto = args.dtype == "auto"
    torch.set_num_threads(max(1, torch.get_num_threads()))
    try:
        policy = _source_policy(ap, args)
        if args.camera_size:
            set_camera_sizes(policy.cfg, args.camera_size)
        observations = None
        if args.observations:
            if not args.reference and not auto:
                ap.error("--observations needs --reference (or --dtype auto)")
            observations = load_observations(args.observations, policy.cfg)
        bounds = parse_bounds(args.bound) if auto else None
    except (OSError, ValueError) as e:
        print(f"export: {error_message(e)}", file=sys.stderr)
        return 2
    try:
        size, ref = _export(policy, args, observations, bounds)
    except (OSError, ValueError, HydraRtError) as e:
        print(f"export: {error_message(e)}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}: {size} bytes")
    if ref:
        print(f"wrote {args.reference}: {ref['ticks']} ticks from {ref['source']}, "
              f"hidden state reset at ticks {ref['resets']}")
    return 0


def set_camera_sizes(cfg, text):
    """Applies --camera-size: each named camera's frames are HxW, resized to the
    size the model was trained at (its current height x width) before the crop."""
    cameras = {c.name: c for c in cfg.cameras}
    for item in text.split(","):
        name, _, size = item.partition("=")
        size, _, interpolation = size.partition(":")
        h, _, w = size.partition("x")
        if name not in cameras:
            raise ValueError(f"--camera-size: no camera {name!r} (cameras: {', '.join(cameras)})")
        if not (h.isdigit() and w.isdigit() and int(h) > 0 and int(w) > 0):
            raise ValueError(f"--camera-size {item!r}: expected NAME=HxW[:linear|area]")
        cam = cameras[name]
        if cam.resize:
            raise ValueError(f"--camera-size: camera {name!r} already resizes")
        cam.resize = {"height": cam.height, "width": cam.width,
                      "interpolation": interpolation or "linear"}
        cam.height, cam.width = int(h), int(w)
    cfg.validate()


def _origin(args):
    """(provenance family, checkpoint path or None) of the policy being exported."""
    if args.source:
        return args.source[0], args.source[1]
    if args.checkpoint:
        return "hydra", args.checkpoint
    return ("preset", None) if args.preset else ("config", None)


def _source_policy(ap, args):
    if args.source:
        family, path = args.source
        if family == "robomimic":
            policy = import_robomimic(path, trust=args.trust_checkpoint)
        elif family == "muse":
            if not args.facts:
                ap.error("--from muse needs --facts FACTS.json")
            policy = import_muse(path, args.facts, trust=args.trust_checkpoint)
        else:
            ap.error(f"--from: unknown family {family!r} (robomimic or muse)")
    elif args.checkpoint:
        policy, _ = read_policy_checkpoint(args.checkpoint, args.trust_checkpoint)
    else:
        cfg = ModelConfig.preset(args.preset) if args.preset else \
            ModelConfig.from_json(open(args.config).read())
        policy = random_policy(cfg, seed=args.seed)
    return policy


if __name__ == "__main__":
    sys.exit(main())
