"""The HYDRA authors' raw per-episode npz layout (one file per demonstration).

    ee_position (T,3), ee_orientation (T,4) xyzw, gripper_pos (T,1), ...,
    image / ego_image (T,H,W,3) uint8, action (T,7), click_state (T,1),
    reward (T,1), done (T,), rollout_timestep (T,)

Every key that is not action / clicks / reward / done / rollout_timestep is an
observation. Files in a directory are read in natural order (ep_2 before ep_10).
"""
import os
import re

import numpy as np

from models.datasets.episode import (CLICK_KEYS, DatasetError, Episode, clicks_from_array,
                                     validate_episode)

NOT_OBS = {"action", "reward", "done", "rollout_timestep", *CLICK_KEYS}


def natural_key(path):
    return [int(s) if s.isdigit() else s for s in re.split(r"(\d+)", os.path.basename(path))]


def episode_files(path):
    """A directory of *.npz, or a list of files, in natural order."""
    if isinstance(path, (list, tuple)):
        return list(path)
    if not os.path.isdir(path):
        raise DatasetError(f"{path}: not a directory of per-episode .npz files")
    files = sorted((os.path.join(path, f) for f in os.listdir(path) if f.endswith(".npz")),
                   key=natural_key)
    if not files:
        raise DatasetError(f"{path}: no .npz episode files")
    return files


def read_episode_file(path, obs_keys=None):
    name = os.path.splitext(os.path.basename(path))[0]
    with np.load(path, allow_pickle=False) as z:
        if "action" not in z:
            raise DatasetError(f"{path}: demo {name}: key 'action': missing")
        click_key = next((k for k in CLICK_KEYS if k in z), None)
        if click_key is None:
            raise DatasetError(f"{path}: demo {name}: key 'click_state': missing "
                               f"(looked for {', '.join(CLICK_KEYS)})")
        keys = obs_keys if obs_keys is not None else [k for k in z.files if k not in NOT_OBS]
        for key in keys:
            if key not in z:
                raise DatasetError(f"{path}: demo {name}: key {key!r}: missing (has {sorted(z.files)})")
        return Episode(
            name=name, obs={k: z[k] for k in keys}, actions=z["action"],
            clicks=clicks_from_array(z[click_key], path, name, click_key),
            rewards=z["reward"].reshape(-1) if "reward" in z else None,
            dones=z["done"].reshape(-1) if "done" in z else None)


def read_episode_npz(path, obs_keys=None, image_shapes=None):
    episodes = []
    for f in episode_files(path):
        ep = read_episode_file(f, obs_keys)
        episodes.append(validate_episode(ep, f, required_obs=obs_keys or (), image_shapes=image_shapes))
    return episodes


def write_episode_npz(directory, episodes):
    """One <name>.npz per episode, with the authors' key names and shapes."""
    os.makedirs(directory, exist_ok=True)
    for ep in episodes:
        n = len(ep)
        done = ep.dones if ep.dones is not None else (np.arange(n) == n - 1)
        np.savez(os.path.join(directory, f"{ep.name}.npz"), **ep.obs,
                 action=ep.actions,
                 click_state=ep.clicks.astype(np.float32).reshape(n, 1),
                 reward=(ep.rewards if ep.rewards is not None else np.zeros(n)).reshape(n, 1),
                 done=np.asarray(done, dtype=bool),
                 rollout_timestep=np.arange(n))
