"""B x H sequence batches from labeled episodes (App. C).

Batch s on rank r comes from a random stream seeded by (seed, r, s): ranks
draw different batches, and a resumed run draws the same ones as before.

Every window of H consecutive steps inside an episode is equally likely.
An episode shorter than H gives one window padded with its last step and
mask 0 on the padding, so padded steps carry no loss.

Targets are normalized per dimension with maps (offset, scale) computed on the
training split only (normalized = (raw - offset) / scale, the blob's
config unnormalizes the outputs with the same maps): waypoints z-scored with a
floor (waypoint_stats), actions min-max to [-1, 1] as robomimic's `min_max`
(action_stats). The action map is computed over the actions the policy is
trained on, HYDRA's relabeled sparse-step actions with the dense ones, so one
map covers both.
"""
import numpy as np

from models.augment import add_sparse_noise


def waypoint_stats(episodes):
    """Per-dim mean and std of all waypoint targets; std + 1e-3 as robomimic's obs stats."""
    w = np.concatenate([ep.waypoints for ep in episodes], axis=0).astype(np.float64)
    return w.mean(axis=0).astype(np.float32), (w.std(axis=0) + 1e-3).astype(np.float32)


ACTION_NORMALIZATIONS = ("min_max", "none")
MIN_MAX_RANGE_EPS = 1e-4   # robomimic: a dim with a smaller range is shifted, not scaled
MIN_MAX_OUTPUT = 0.999999  # robomimic: just inside the tanh head's (-1, 1)


def action_stats(episodes, method="min_max"):
    """(offset, scale) float32 per action dim over every step of `episodes`, or None
    for "none". min_max is robomimic's (utils/dataset.py action_stats_to_normalization_stats):
    min -> -0.999999, max -> 0.999999; a dim whose range is below 1e-4 keeps scale 1
    and offset min (it maps to 0)."""
    if method not in ACTION_NORMALIZATIONS:
        raise ValueError(f"action normalization must be one of {ACTION_NORMALIZATIONS}, "
                         f"got {method!r}")
    if method == "none":
        return None
    a = np.concatenate([ep.actions for ep in episodes], axis=0).astype(np.float32)
    lo, hi = a.min(axis=0), a.max(axis=0)
    span = hi - lo
    flat = span < MIN_MAX_RANGE_EPS
    span[flat] = 2 * MIN_MAX_OUTPUT
    scale = span / np.float32(2 * MIN_MAX_OUTPUT)
    offset = lo + scale * np.float32(MIN_MAX_OUTPUT)
    offset[flat] = lo[flat]
    return offset.astype(np.float32), scale.astype(np.float32)


def window(arr, start, horizon):
    piece = arr[start:start + horizon]
    if len(piece) < horizon:
        pad = [(0, horizon - len(piece))] + [(0, 0)] * (arr.ndim - 1)
        piece = np.pad(piece, pad, mode="edge")
    return piece


class SequenceSampler:
    """action_map: (offset, scale) of the actions, None to leave them as they are."""

    def __init__(self, episodes, horizon, batch_size, waypoint_mean, waypoint_std, seed=0, rank=0,
                 sparse_noise=None, action_map=None):
        if not episodes:
            raise ValueError("no episodes to sample from")
        self.episodes, self.horizon, self.batch_size = episodes, horizon, batch_size
        self.windows = [(i, s) for i, ep in enumerate(episodes)
                        for s in range(max(len(ep) - horizon, 0) + 1)]
        self.mean, self.std = waypoint_mean, waypoint_std
        self.action_offset, self.action_scale = action_map if action_map is not None else (0, 1)
        self.sparse_noise = sparse_noise or {}
        self.seed, self.rank = seed, rank

    def sample(self, step):
        """dict of numpy arrays: 'obs' {key: [B,H,...]}, 'actions_normalized', 'modes',
        'mode_targets', 'waypoints_normalized', 'mask'."""
        rng = np.random.default_rng([self.seed, self.rank, step])
        picks = rng.integers(0, len(self.windows), size=self.batch_size)
        return self._batch([self.windows[p] for p in picks], rng)

    def sweep(self):
        """Every step once: the episodes cut into consecutive windows of the horizon (the
        last one masked), in batches of up to batch_size, without noise. For a validation loss."""
        h = self.horizon
        rows = [(i, s) for i, ep in enumerate(self.episodes) for s in range(0, len(ep), h)]
        for k in range(0, len(rows), self.batch_size):
            yield self._batch(rows[k:k + self.batch_size], None)

    def _batch(self, rows, rng):
        h = self.horizon
        eps = [self.episodes[i] for i, _ in rows]
        stack = lambda get: np.stack([window(get(ep), s, h) for ep, (_, s) in zip(eps, rows)])
        modes = stack(lambda ep: ep.modes).astype(np.float32)
        obs = {k: stack(lambda ep: ep.obs[k]) for k in eps[0].obs}
        if self.sparse_noise and rng is not None:
            obs = add_sparse_noise(obs, modes, self.sparse_noise, rng)
        mask = np.stack([np.arange(h) < len(ep) - s for ep, (_, s) in zip(eps, rows)])
        return {"obs": obs,
                "actions_normalized": ((stack(lambda ep: ep.actions) - self.action_offset)
                                       / self.action_scale).astype(np.float32),
                "modes": modes,
                "mode_targets": stack(lambda ep: ep.mode_targets).astype(np.float32),
                "waypoints_normalized": (stack(lambda ep: ep.waypoints) - self.mean) / self.std,
                "mask": mask.astype(np.float32)}
