"""Waypoint-period augmentation (App. B): proprio noise on sparse steps only.

Dense steps (object interaction) stay clean; sparse steps see the same
waypoint from perturbed poses, which regularizes SparseNet. Targets are kept.
"""
import numpy as np


def parse_noise(spec):
    """'ee_position=0.005,ee_orientation=0.0005' -> {key: std}."""
    out = {}
    for item in filter(None, (s.strip() for s in (spec or "").split(","))):
        key, _, std = item.partition("=")
        if not std:
            raise ValueError(f"noise spec item {item!r} must be key=std")
        out[key] = float(std)
    return out


def add_sparse_noise(obs, modes, stds, rng):
    """obs: {key: [B, H, D]} float arrays; modes [B, H]. Returns new arrays for the noised keys."""
    sparse = (np.asarray(modes) == 0)[..., None]
    out = dict(obs)
    for key, std in stds.items():
        if key not in obs:
            raise KeyError(f"sparse noise key {key!r} is not an observation (have {sorted(obs)})")
        x = obs[key]
        out[key] = (x + sparse * rng.normal(0.0, std, size=x.shape)).astype(x.dtype)
    return out
