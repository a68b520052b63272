"""hydra-rt sim demos: expert demonstrations from the MuJoCo tasks, read back
as the HYDRA authors' per-episode npz and converted to robomimic HDF5."""
import re

import numpy as np
import pytest

from hydra_cli import hydra_rt, needs_hydra_rt
from models.datasets.convert import main as convert_main
from models.datasets.episode_npz import read_episode_npz
from models.datasets.robomimic_hdf5 import read_robomimic_hdf5
from models.relabel import label_modes

pytestmark = needs_hydra_rt


@pytest.fixture(scope="module")
def with_sim():
    if hydra_rt("sim", "--help").returncode != 0:
        pytest.skip("hydra-rt built without the sim (HYDRA_BUILD_SIM=OFF)")


@pytest.mark.parametrize("task", ["transport", "insert"])
def test_demos_are_read_by_episode_npz(with_sim, task, tmp_path):
    r = hydra_rt("sim", "demos", "--task", task, "--demos", 3, "--seed", 10, "--out", tmp_path / "d")
    assert r.returncode == 0, r.stderr
    written = int(re.search(r": (\d+) demos of task", r.stdout).group(1))
    assert f"expert success: {written}/3" in r.stdout
    assert re.search(r"ticks sparse [\d.]+%, dense [\d.]+%", r.stdout), r.stdout
    assert written >= 2, r.stdout
    eps = read_episode_npz(str(tmp_path / "d"))
    assert [e.name for e in eps] == [f"demo_{i}" for i in range(written)]
    for ep in eps:
        n = len(ep)
        assert n > 50
        assert ep.obs["ee_position"].shape == (n, 3)
        assert ep.obs["ee_orientation"].shape == (n, 4)
        np.testing.assert_allclose(np.linalg.norm(ep.obs["ee_orientation"], axis=1), 1, atol=1e-3)
        assert ep.obs["gripper_pos"].shape == (n, 1)
        assert ep.obs["object"].shape == (n, 17)
        assert ep.actions.shape == (n, 7)
        assert np.abs(ep.actions[:, :3]).max() <= 0.025 + 1e-6
        assert ep.rewards[-1] == 1 and ep.dones[-1] == 1 and ep.dones[:-1].sum() == 0
        modes, _ = label_modes(ep.clicks)
        # Both modes, and a single click (a waypoint) outside the dense periods.
        assert 0.1 < modes.mean() < 0.7
        assert (ep.clicks & (modes == 0)).sum() == 1
    convert_main([str(tmp_path / "d"), str(tmp_path / "demos.hdf5"), "--valid-fraction", "0.34"])
    back = read_robomimic_hdf5(str(tmp_path / "demos.hdf5"))
    assert len(back) == written
    np.testing.assert_array_equal(back[0].actions, eps[0].actions)


def test_unknown_task_is_a_usage_error(with_sim, tmp_path):
    r = hydra_rt("sim", "demos", "--task", "stack", "--out", tmp_path)
    assert r.returncode == 2
    assert "stack" in r.stderr
