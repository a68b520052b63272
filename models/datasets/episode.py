"""One demonstration in memory, and the checks every reader applies to it.

Readers of each on-disk layout return a list of Episode; errors name the file,
the demo and the key so a user can find the bad array.
"""
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence

import numpy as np


class DatasetError(ValueError):
    """A dataset file that cannot be trained on; the message names demo and key."""


@dataclass
class Episode:
    name: str                       # "demo_3" (HDF5) or the npz file stem
    obs: Dict[str, np.ndarray]      # every array [N, ...]
    actions: np.ndarray             # [N, A] float
    clicks: np.ndarray              # [N] bool: the demonstrator's button per step
    rewards: Optional[np.ndarray] = None  # [N]
    dones: Optional[np.ndarray] = None    # [N]
    attrs: dict = field(default_factory=dict)

    def __len__(self):
        return len(self.actions)


def is_image_key(key, array):
    return array.ndim == 4 or key.endswith("image")


def fail(source, episode, key, problem):
    raise DatasetError(f"{source}: demo {episode}: key {key!r}: {problem}")


def validate_episode(ep: Episode, source: str, required_obs: Sequence[str] = (),
                     image_shapes: Optional[Dict[str, tuple]] = None):
    """Raise DatasetError unless every array has N rows, is finite, and images are uint8 HxWx3.

    required_obs: observation keys that must exist. image_shapes: {key: (H, W)}
    expected for camera keys (from the model config)."""
    n = len(ep.actions)
    if ep.actions.ndim != 2:
        fail(source, ep.name, "actions", f"expected shape [N, A], got {ep.actions.shape}")
    if n == 0:
        fail(source, ep.name, "actions", "episode has no steps")
    arrays = {"actions": ep.actions, "clicks": ep.clicks}
    arrays.update({k: v for k, v in (("rewards", ep.rewards), ("dones", ep.dones)) if v is not None})
    arrays.update({f"obs/{k}": v for k, v in ep.obs.items()})
    for key in required_obs:
        if key not in ep.obs:
            fail(source, ep.name, f"obs/{key}", f"missing (has {sorted(ep.obs)})")
    for key, arr in arrays.items():
        if len(arr) != n:
            fail(source, ep.name, key, f"length {len(arr)} != {n} steps of 'actions'")
        if np.issubdtype(arr.dtype, np.floating) and not np.all(np.isfinite(arr)):
            bad = int(np.argwhere(~np.isfinite(arr.reshape(n, -1)))[0, 0])
            fail(source, ep.name, key, f"non-finite value at step {bad}")
    for key, arr in ep.obs.items():
        if not is_image_key(key, arr):
            continue
        if arr.dtype != np.uint8:
            fail(source, ep.name, f"obs/{key}", f"image dtype must be uint8, got {arr.dtype}")
        if arr.ndim != 4 or arr.shape[-1] != 3:
            fail(source, ep.name, f"obs/{key}", f"image shape must be [N, H, W, 3], got {arr.shape}")
        want = (image_shapes or {}).get(key)
        if want is not None and tuple(arr.shape[1:3]) != tuple(want):
            fail(source, ep.name, f"obs/{key}",
                 f"image size {arr.shape[1]}x{arr.shape[2]} != config {want[0]}x{want[1]}")
    return ep


def clicks_from_array(arr, source, episode, key):
    """Per-step click array of shape [N] or [N, 1] (bool or 0/1 numbers) -> bool [N]."""
    a = np.asarray(arr)
    if a.ndim == 2 and a.shape[1] == 1:
        a = a[:, 0]
    if a.ndim != 1:
        fail(source, episode, key, f"clicks must be [N] or [N, 1], got {a.shape}")
    if np.issubdtype(a.dtype, np.floating) and not np.all(np.isfinite(a)):
        fail(source, episode, key, "non-finite click value")
    return a > 0


# Names a per-step click array goes by: ours, the OXE/RLDS export, the authors' raw data.
CLICK_KEYS = ("clicks", "is_dense", "click_state")
