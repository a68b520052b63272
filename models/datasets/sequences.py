"""B x H sequence batches from labeled episodes (App. C).

Batch s on rank r comes from a random stream seeded by (seed, r, s): ranks
draw different batches, and a resumed run draws the same ones as before.

Every window of H consecutive steps inside an episode is equally likely.
An episode shorter than H gives one window padded with its last step and
mask 0 on the padding, so padded steps carry no loss.
"""
import numpy as np

from models.augment import add_sparse_noise


def waypoint_stats(episodes):
    """Per-dim mean and std of all waypoint targets; std + 1e-3 as robomimic's obs stats."""
    w = np.concatenate([ep.waypoints for ep in episodes], axis=0).astype(np.float64)
    return w.mean(axis=0).astype(np.float32), (w.std(axis=0) + 1e-3).astype(np.float32)


def window(arr, start, horizon):
    piece = arr[start:start + horizon]
    if len(piece) < horizon:
        pad = [(0, horizon - len(piece))] + [(0, 0)] * (arr.ndim - 1)
        piece = np.pad(piece, pad, mode="edge")
    return piece


class SequenceSampler:
    def __init__(self, episodes, horizon, batch_size, waypoint_mean, waypoint_std, seed=0, rank=0,
                 sparse_noise=None):
        if not episodes:
            raise ValueError("no episodes to sample from")
        self.episodes, self.horizon, self.batch_size = episodes, horizon, batch_size
        self.windows = [(i, s) for i, ep in enumerate(episodes)
                        for s in range(max(len(ep) - horizon, 0) + 1)]
        self.mean, self.std = waypoint_mean, waypoint_std
        self.sparse_noise = sparse_noise or {}
        self.seed, self.rank = seed, rank

    def sample(self, step):
        """dict of numpy arrays: 'obs' {key: [B,H,...]}, 'actions', 'modes', 'mode_targets',
        'waypoints_normalized', 'mask'."""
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
                "actions": stack(lambda ep: ep.actions).astype(np.float32),
                "modes": modes,
                "mode_targets": stack(lambda ep: ep.mode_targets).astype(np.float32),
                "waypoints_normalized": (stack(lambda ep: ep.waypoints) - self.mean) / self.std,
                "mask": mask.astype(np.float32)}
