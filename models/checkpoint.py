"""The one owner of checkpoint files: hydra-rt's own (config + state_dict,
written by training) and the loading of anyone's `.pt` / `.pth`.

A PyTorch checkpoint is a pickle, and a pickle can name any callable
(`os.system`, `builtins.exec`): loading one that a stranger wrote runs their
code. `read_checkpoint` unpickles with an allow-list of the types weights,
optimizer states and the upstream projects' metadata are made of (tensors,
storages, dtypes, OrderedDict, numpy arrays, plain values); anything else is
refused with a `CheckpointError` naming the type, unless the caller passes
`trust=True` (the CLIs' --trust-checkpoint).

torch.load cannot do this on Debian's torch 1.13: it drops a custom
`pickle_module`, and its `weights_only` unpickler refuses floats (BINFLOAT),
which every config holds. So the allow-list unpickler is handed to the two
loaders behind torch.load (zip and legacy format) directly."""
import collections
import io
import os
import pickle

import torch
import torch.serialization as serialization

TRUST_FLAG = "--trust-checkpoint"


class CheckpointError(ValueError):
    """A checkpoint that cannot be read, or that names a type outside the allow-list."""


def _allowed_globals():
    allowed = {
        ("collections", "OrderedDict"): collections.OrderedDict,
        ("torch", "Size"): torch.Size,
        ("torch._utils", "_rebuild_tensor"): torch._utils._rebuild_tensor,
        ("torch._utils", "_rebuild_tensor_v2"): torch._utils._rebuild_tensor_v2,
        ("torch._utils", "_rebuild_parameter"): torch._utils._rebuild_parameter,
        ("torch.nn.parameter", "Parameter"): torch.nn.Parameter,
        ("torch.serialization", "_get_layout"): serialization._get_layout,
    }
    for name in ("float16", "bfloat16", "float32", "float64", "int8", "uint8", "int16",
                 "int32", "int64", "bool"):
        allowed[("torch", name)] = getattr(torch, name)
    for cls in list(torch._tensor_classes) + list(torch._storage_classes):
        allowed[(cls.__module__, cls.__name__)] = cls
    import _codecs
    import numpy as np
    import numpy.core.multiarray as multiarray
    allowed.update({  # numpy arrays and scalars (normalization stats): data, not code
        ("numpy.core.multiarray", "_reconstruct"): multiarray._reconstruct,
        ("numpy.core.multiarray", "scalar"): multiarray.scalar,
        ("numpy", "ndarray"): np.ndarray,
        ("numpy", "dtype"): np.dtype,
        ("_codecs", "encode"): _codecs.encode,  # how protocol 2 pickles bytes
    })
    return allowed


class _Refused(pickle.UnpicklingError):
    def __init__(self, qualname):
        super().__init__(qualname)
        self.qualname = qualname


class _AllowListUnpickler(pickle.Unpickler):
    allowed = None

    def find_class(self, module, name):
        if _AllowListUnpickler.allowed is None:
            _AllowListUnpickler.allowed = _allowed_globals()
        found = _AllowListUnpickler.allowed.get((module, name))
        if found is None:
            raise _Refused(f"{module}.{name}")
        return found


class _AllowListPickleModule:
    """What torch's loaders use of a pickle module."""
    Unpickler = _AllowListUnpickler

    @staticmethod
    def load(file, **kwargs):
        return _AllowListUnpickler(file, **kwargs).load()


def read_checkpoint(path, trust=False):
    """torch.load(path) on the CPU, refusing code unless `trust`. Every failure
    is a CheckpointError with a one-line message."""
    try:
        with open(path, "rb") as f:
            data = io.BytesIO(f.read())
    except OSError as e:
        raise CheckpointError(f"checkpoint {path}: {e.strerror or e}") from None
    module = pickle if trust else _AllowListPickleModule
    try:
        if serialization._is_zipfile(data):
            with serialization._open_zipfile_reader(data) as archive:
                return serialization._load(archive, "cpu", module, encoding="utf-8")
        return serialization._legacy_load(data, "cpu", module, encoding="utf-8")
    except _Refused as e:
        raise CheckpointError(
            f"checkpoint {path} names the type {e.qualname}, which could run code when "
            f"loaded; refused (pass {TRUST_FLAG} only if you trust who made this file)") from None
    except Exception as e:  # a damaged or foreign file: torch raises many kinds
        raise _unreadable(path, e) from None


def _unreadable(path, e):
    detail = str(e).strip().splitlines()[0] if str(e).strip() else "no detail"
    return CheckpointError(f"checkpoint {path} is not a readable PyTorch checkpoint "
                           f"({type(e).__name__}: {detail})")


def save_policy_checkpoint(path, policy, **extra):
    """hydra-rt's checkpoint: {'config', 'state_dict'} plus `extra` entries
    (training adds optimizer, step, options); written atomically."""
    tmp = f"{path}.tmp"
    torch.save({"config": policy.cfg.to_dict(), "state_dict": policy.state_dict(), **extra}, tmp)
    os.replace(tmp, path)


def read_policy_checkpoint(path, trust=False):
    """(HydraPolicy in eval mode, the checkpoint dict) from a hydra-rt checkpoint."""
    from models.config import ModelConfig
    from models.policy import HydraPolicy
    ckpt = read_checkpoint(path, trust)
    if not isinstance(ckpt, dict) or "config" not in ckpt or "state_dict" not in ckpt:
        raise CheckpointError(f"checkpoint {path}: expected a dict with 'config' and 'state_dict' "
                              "(a hydra-rt training checkpoint)")
    try:
        policy = HydraPolicy(ModelConfig.from_dict(ckpt["config"]))
        state = dict(ckpt["state_dict"])
        if "waypoint_mean" in state:  # written before the config held the waypoint's map
            policy.set_normalization(waypoint=(state.pop("waypoint_mean").numpy(),
                                               state.pop("waypoint_std").numpy()))
        policy.load_state_dict(state)
    except (KeyError, TypeError, RuntimeError) as e:
        detail = str(e).strip().splitlines()[0]
        raise CheckpointError(f"checkpoint {path}: config and weights do not fit "
                              f"({type(e).__name__}: {detail})") from None
    return policy.eval(), ckpt
