"""B x H batches, waypoint statistics and sparse-only proprio noise."""
import numpy as np
import pytest

from models.augment import add_sparse_noise, parse_noise
from models.datasets.sequences import SequenceSampler, action_stats, waypoint_stats
from models.relabel import LabeledEpisode


def labeled(name, n, offset):
    t = np.arange(n, dtype=np.float32)
    modes = (np.arange(n) % 4 >= 2).astype(np.int64)
    return LabeledEpisode(name=name, obs={"pos": np.stack([t + offset] * 3, 1)},
                          actions=np.stack([t + offset] * 7, 1), modes=modes,
                          mode_targets=modes.astype(np.float32),
                          waypoints=np.stack([t + offset] * 7, 1))


def test_windows_masks_and_streams():
    eps = [labeled("long", 12, 0.0), labeled("short", 3, 100.0)]
    mean, std = waypoint_stats(eps)
    s = SequenceSampler(eps, horizon=5, batch_size=64, waypoint_mean=mean, waypoint_std=std, seed=1)
    assert len(s.windows) == (12 - 5 + 1) + 1
    b = s.sample(step=0)
    assert b["obs"]["pos"].shape == (64, 5, 3) and b["actions_normalized"].shape == (64, 5, 7)
    for i in range(64):
        x = b["actions_normalized"][i, :, 0]
        if x[0] >= 100:  # the short demo: 3 real steps, then its last step repeated under mask 0
            assert x.tolist() == [100, 101, 102, 102, 102] and b["mask"][i].tolist() == [1, 1, 1, 0, 0]
        else:
            assert np.all(np.diff(x) == 1) and b["mask"][i].min() == 1
    np.testing.assert_allclose(b["waypoints_normalized"] * std + mean, b["actions_normalized"],
                               rtol=1e-5, atol=1e-4)
    again = s.sample(step=0)
    np.testing.assert_array_equal(again["actions_normalized"], b["actions_normalized"])
    other_rank = SequenceSampler(eps, 5, 64, mean, std, seed=1, rank=1).sample(step=0)
    assert not np.array_equal(other_rank["actions_normalized"], b["actions_normalized"])
    assert not np.array_equal(s.sample(step=1)["actions_normalized"], b["actions_normalized"])


def test_action_stats_are_robomimics_min_max():
    eps = [labeled("a", 4, 0.0), labeled("b", 4, 4.0)]
    eps[0].actions[:, 6] = eps[1].actions[:, 6] = 0.5  # a constant dim: shifted, not scaled
    offset, scale = action_stats(eps)
    a = np.concatenate([ep.actions for ep in eps])
    z = (a - offset) / scale
    np.testing.assert_allclose(z[:, :6].min(0), -0.999999, atol=1e-6)
    np.testing.assert_allclose(z[:, :6].max(0), 0.999999, atol=1e-6)
    assert scale[6] == 1 and offset[6] == np.float32(0.5) and np.all(z[:, 6] == 0)
    assert action_stats(eps, "none") is None
    with pytest.raises(ValueError, match="must be one of"):
        action_stats(eps, "gaussian")
    s = SequenceSampler(eps, 3, 8, *waypoint_stats(eps), action_map=(offset, scale))
    b = s.sample(0)
    assert b["actions_normalized"].min() >= -1 and b["actions_normalized"].max() <= 1


def test_waypoint_stats():
    eps = [labeled("a", 4, 0.0), labeled("b", 4, 4.0)]
    mean, std = waypoint_stats(eps)
    np.testing.assert_allclose(mean, 3.5)
    np.testing.assert_allclose(std, np.arange(8).std() + 1e-3, rtol=1e-6)


def test_sparse_noise_touches_only_sparse_steps():
    rng = np.random.default_rng(0)
    obs = {"pos": np.zeros((2, 6, 3), np.float32), "other": np.zeros((2, 6, 2), np.float32)}
    modes = np.array([[0, 0, 1, 1, 0, 1]] * 2)
    out = add_sparse_noise(obs, modes, {"pos": 0.01}, rng)
    moved = np.abs(out["pos"]).sum(-1) > 0
    np.testing.assert_array_equal(moved, modes == 0)
    assert out["pos"].std() < 0.02 and out["pos"].dtype == np.float32
    assert out["other"] is obs["other"]
    with pytest.raises(KeyError, match="'vel' is not an observation"):
        add_sparse_noise(obs, modes, {"vel": 0.1}, rng)


def test_parse_noise():
    assert parse_noise("ee_position=0.005, ee_orientation=0.0005") == \
        {"ee_position": 0.005, "ee_orientation": 0.0005}
    assert parse_noise("") == {}
    with pytest.raises(ValueError, match="key=std"):
        parse_noise("ee_position")
