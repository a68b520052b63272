"""The synthetic reach-grasp-insert demonstrations look like a button-labelling human's."""
import numpy as np

from models.datasets.episode import validate_episode
from models.relabel import label_modes
from models.synthetic_demos import MAX_STEP, make_demos, task_config


def runs(x):
    """Run-length encoding: [(value, length), ...]."""
    out = []
    for v in x:
        if out and out[-1][0] == v:
            out[-1][1] += 1
        else:
            out.append([v, 1])
    return [(int(v), n) for v, n in out]


def test_seeded_and_valid():
    a, b, c = make_demos(3, seed=5), make_demos(3, seed=5), make_demos(3, seed=6)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.actions, y.actions)
        validate_episode(x, "synthetic", required_obs=[d.name for d in task_config().low_dim])
    assert not np.array_equal(a[0].actions[:5], c[0].actions[:5])


def test_button_labels_give_reach_grasp_carry_insert():
    for ep in make_demos(8, seed=0):
        c = ep.clicks.astype(int)
        modes, _ = label_modes(c)
        segments = [v for v, _ in runs(modes)]
        assert segments == [0, 1, 0, 1], runs(modes)
        click_runs = [n for v, n in runs(c) if v == 1]
        assert len(click_runs) == 3 and click_runs[1] == 1  # held, one single click, held
        assert c[-1] == 1  # the insert is held to the end


def test_motion_limits_and_consistency():
    for ep in make_demos(8, seed=1):
        pos, a = ep.obs["ee_position"], ep.actions
        assert np.linalg.norm(a[:, :3], axis=1).max() <= MAX_STEP + 1e-6
        np.testing.assert_allclose(pos[1:] - pos[:-1], a[:-1, :3], atol=0.002)
        np.testing.assert_allclose(np.linalg.norm(ep.obs["ee_orientation"], axis=1), 1.0, atol=1e-5)
        grip = ep.obs["gripper_pos"][:, 0]
        assert grip.min() >= 0 and grip.max() == 1.0 and grip[-1] < 0.5  # closed, then released
        modes, _ = label_modes(ep.clicks)
        speed = np.linalg.norm(a[:, :3], axis=1)
        assert speed[modes == 1].mean() < 0.75 * speed[modes == 0].mean()  # finer dense motion


def test_reaches_are_curved():
    bends = []
    for ep in make_demos(8, seed=2):
        modes, _ = label_modes(ep.clicks)
        first_dense = int(np.argmax(modes))
        path = ep.obs["ee_position"][:first_dense + 1]
        d = path[-1] - path[0]
        off = path - path[0]
        perp = off - np.outer(off @ d / (d @ d), d)
        bends.append(np.linalg.norm(perp, axis=1).max())
    assert np.median(bends) > 0.01  # metres off the straight line


def test_rendered_images():
    ep = make_demos(1, seed=0, image_size=32)[0]
    img = ep.obs["image"]
    assert img.dtype == np.uint8 and img.shape == (len(ep), 32, 32, 3)
    assert not np.array_equal(img[0], img[len(ep) // 2])
    blue = (img[..., 2] > 150) & (img[..., 0] < 80)
    assert blue.reshape(len(ep), -1).any(axis=1).all()  # the gripper is in view every frame
