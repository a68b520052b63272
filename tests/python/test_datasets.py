"""robomimic HDF5 and per-episode npz readers, the converter, and their error messages."""
import h5py
import numpy as np
import pytest

from models.datasets.convert import main as convert_main, read_dataset, write_dataset
from models.datasets.episode import DatasetError, Episode
from models.datasets.episode_npz import read_episode_npz, write_episode_npz
from models.datasets.robomimic_hdf5 import read_robomimic_hdf5, write_robomimic_hdf5


def episode(name, n, seed=0, image=True):
    rng = np.random.default_rng(seed)
    obs = {"ee_position": rng.normal(size=(n, 3)).astype(np.float32),
           "ee_orientation": rng.normal(size=(n, 4)).astype(np.float32)}
    if image:
        obs["image"] = rng.integers(0, 256, size=(n, 6, 8, 3), dtype=np.uint8)
    return Episode(name=name, obs=obs, actions=rng.normal(size=(n, 7)).astype(np.float32),
                   clicks=rng.random(n) < 0.5, rewards=np.zeros(n), dones=np.arange(n) == n - 1)


def assert_same(a, b):
    assert sorted(a.obs) == sorted(b.obs)
    for k in a.obs:
        np.testing.assert_array_equal(a.obs[k], b.obs[k])
        assert a.obs[k].dtype == b.obs[k].dtype
    np.testing.assert_array_equal(a.actions, b.actions)
    np.testing.assert_array_equal(a.clicks, b.clicks)


def test_hdf5_round_trip_with_masks(tmp_path):
    eps = [episode(f"demo_{i}", 5 + i, seed=i) for i in range(3)]
    path = tmp_path / "d.hdf5"
    write_robomimic_hdf5(path, eps, masks={"train": ["demo_0", "demo_2"], "valid": ["demo_1"]})
    back = read_robomimic_hdf5(path)
    assert [e.name for e in back] == ["demo_0", "demo_1", "demo_2"]
    for a, b in zip(eps, back):
        assert_same(a, b)
    assert [e.name for e in read_robomimic_hdf5(path, filter_key="train")] == ["demo_0", "demo_2"]
    with pytest.raises(DatasetError, match="'mask/test': missing"):
        read_robomimic_hdf5(path, filter_key="test")
    only = read_robomimic_hdf5(path, obs_keys=["ee_position"])
    assert list(only[0].obs) == ["ee_position"]


def write_raw_demos(path, lengths, click_key="clicks", in_obs=False):
    with h5py.File(path, "w") as f:
        for i, n in lengths.items():
            g = f.create_group(f"data/demo_{i}")
            g["actions"] = np.full((n, 2), float(i), np.float32)
            g["obs/pos"] = np.zeros((n, 3), np.float32)
            (g["obs"] if in_obs else g)[click_key] = np.ones((n, 1), np.float32)


def test_hdf5_demos_sorted_numerically_and_click_key_variants(tmp_path):
    path = tmp_path / "d.hdf5"
    write_raw_demos(path, {10: 3, 2: 4, 0: 2}, click_key="click_state", in_obs=True)
    eps = read_robomimic_hdf5(path)
    assert [e.name for e in eps] == ["demo_0", "demo_2", "demo_10"]
    assert list(eps[1].obs) == ["pos"]  # the click array is not an observation
    assert eps[1].clicks.tolist() == [True] * 4
    write_raw_demos(path, {0: 2}, click_key="is_dense")
    assert read_robomimic_hdf5(path)[0].clicks.shape == (2,)


@pytest.mark.parametrize("breaks, message", [
    (lambda g: g.__delitem__("actions"), "demo demo_1: key 'actions': missing"),
    (lambda g: g.__delitem__("clicks"), "demo demo_1: key 'clicks': missing"),
    (lambda g: g.__delitem__("obs/pos"), "demo demo_1: key 'obs/pos': missing"),
    (lambda g: g["obs"].create_dataset("vel", data=np.zeros((2, 3))),
     "demo demo_1: key 'obs/vel': length 2 != 4"),
    (lambda g: g["actions"].__setitem__((3, 1), np.nan),
     "demo demo_1: key 'actions': non-finite value at step 3"),
    (lambda g: g["obs"].create_dataset("cam_image", data=np.zeros((4, 6, 8, 3), np.float32)),
     "demo demo_1: key 'obs/cam_image': image dtype must be uint8"),
    (lambda g: g["obs"].create_dataset("cam_image", data=np.zeros((4, 6, 8), np.uint8)),
     r"demo demo_1: key 'obs/cam_image': image shape must be \[N, H, W, 3\]"),
    (lambda g: g.attrs.__setitem__("num_samples", 9), "demo demo_1: key 'num_samples'"),
])
def test_hdf5_errors_name_demo_and_key(tmp_path, breaks, message):
    path = tmp_path / "d.hdf5"
    write_raw_demos(path, {0: 3, 1: 4})
    with h5py.File(path, "a") as f:
        breaks(f["data/demo_1"])
    with pytest.raises(DatasetError, match=message):
        read_robomimic_hdf5(path, obs_keys=["pos"] if "obs/pos" in message else None)


def test_image_size_checked_against_config(tmp_path):
    path = tmp_path / "d.hdf5"
    write_robomimic_hdf5(path, [episode("demo_0", 3)])
    assert read_robomimic_hdf5(path, image_shapes={"image": (6, 8)})
    with pytest.raises(DatasetError, match="'obs/image': image size 6x8 != config 84x84"):
        read_robomimic_hdf5(path, image_shapes={"image": (84, 84)})


def test_npz_round_trip_in_natural_order(tmp_path):
    eps = [episode(f"ep_{i}", 4 + i, seed=i) for i in (10, 2, 1)]
    write_episode_npz(tmp_path, eps)
    back = read_episode_npz(tmp_path)
    assert [e.name for e in back] == ["ep_1", "ep_2", "ep_10"]
    for a, b in zip(sorted(eps, key=lambda e: int(e.name[3:])), back):
        assert_same(a, b)
    with np.load(tmp_path / "ep_2.npz") as z:  # the authors' key names and shapes
        assert z["click_state"].shape == (6, 1) and z["action"].shape == (6, 7)
        assert z["done"].tolist() == [False] * 5 + [True]


def test_npz_errors_name_demo_and_key(tmp_path):
    n = 3
    np.savez(tmp_path / "ep_0.npz", action=np.zeros((n, 7)), ee_position=np.zeros((n, 3)))
    with pytest.raises(DatasetError, match="demo ep_0: key 'click_state': missing"):
        read_episode_npz(tmp_path)
    np.savez(tmp_path / "ep_0.npz", action=np.zeros((n, 7)), click_state=np.zeros((n, 1)),
             ee_position=np.zeros((n + 1, 3)))
    with pytest.raises(DatasetError, match="demo ep_0: key 'obs/ee_position': length 4 != 3"):
        read_episode_npz(tmp_path)
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="no .npz episode files"):
        read_episode_npz(tmp_path / "empty")


def test_converter_both_ways(tmp_path):
    eps = [episode(f"demo_{i}", 4 + i, seed=i) for i in range(4)]
    write_dataset(tmp_path / "a.hdf5", eps)
    convert_main([str(tmp_path / "a.hdf5"), str(tmp_path / "npz")])
    convert_main([str(tmp_path / "npz"), str(tmp_path / "b.hdf5"), "--valid-fraction", "0.25"])
    back = read_dataset(tmp_path / "b.hdf5")
    for a, b in zip(eps, back):
        assert_same(a, b)
    assert [e.name for e in read_dataset(tmp_path / "b.hdf5", filter_key="valid")] == ["demo_3"]
    assert len(read_dataset(tmp_path / "b.hdf5", filter_key="train")) == 3
