"""robomimic's HDF5 layout, plus a per-step click array.

    /data                 attrs: total, env_args (JSON)
    /data/demo_<i>        attrs: num_samples
        actions (N, A), rewards (N,), dones (N,), obs/<key> (N, ...)
        clicks | is_dense | click_state (N,) or (N, 1)   (in the demo or in obs/)
    /mask/<filter_key>    demo names (e.g. train, valid)

Demo keys are not zero-padded; they are sorted numerically, as robomimic does.
"""
import json
import os

import h5py
import numpy as np

from models.datasets.episode import (CLICK_KEYS, DatasetError, Episode, clicks_from_array,
                                     validate_episode)


def demo_names(data, source):
    names = [k for k in data.keys() if k.startswith("demo_")]
    try:
        return sorted(names, key=lambda k: int(k[len("demo_"):]))
    except ValueError:
        raise DatasetError(f"{source}: demo names must be demo_<integer>, got {sorted(names)}")


def find_clicks(demo, source, name):
    for group in (demo, demo.get("obs")):
        for key in CLICK_KEYS:
            if group is not None and key in group:
                return clicks_from_array(group[key][()], source, name, key), key
    raise DatasetError(f"{source}: demo {name}: key 'clicks': missing "
                       f"(looked for {', '.join(CLICK_KEYS)} in the demo and in obs/)")


def read_demo(demo, name, source, obs_keys):
    if "actions" not in demo:
        raise DatasetError(f"{source}: demo {name}: key 'actions': missing")
    if "obs" not in demo:
        raise DatasetError(f"{source}: demo {name}: key 'obs': missing")
    clicks, click_key = find_clicks(demo, source, name)
    keys = obs_keys if obs_keys is not None else [k for k in demo["obs"] if k != click_key]
    obs = {}
    for key in keys:
        if key not in demo["obs"]:
            raise DatasetError(f"{source}: demo {name}: key 'obs/{key}': missing "
                               f"(has {sorted(demo['obs'])})")
        obs[key] = demo["obs"][key][()]
    actions = demo["actions"][()]
    ep = Episode(name=name, obs=obs, actions=actions, clicks=clicks,
                 rewards=demo["rewards"][()] if "rewards" in demo else None,
                 dones=demo["dones"][()] if "dones" in demo else None,
                 attrs=dict(demo.attrs))
    declared = ep.attrs.get("num_samples")
    if declared is not None and int(declared) != len(actions):
        raise DatasetError(f"{source}: demo {name}: key 'num_samples': attribute says "
                           f"{int(declared)} steps, 'actions' has {len(actions)}")
    return ep


def read_robomimic_hdf5(path, filter_key=None, obs_keys=None, image_shapes=None):
    """All demos (or those listed in mask/<filter_key>), sorted numerically.

    obs_keys: read only these observation keys (each must exist)."""
    source = str(path)
    with h5py.File(path, "r") as f:
        if "data" not in f:
            raise DatasetError(f"{source}: key 'data': missing (not a robomimic file)")
        names = demo_names(f["data"], source)
        if filter_key is not None:
            mask_key = f"mask/{filter_key}"
            if mask_key not in f:
                raise DatasetError(f"{source}: key {mask_key!r}: missing "
                                   f"(has {sorted(f['mask']) if 'mask' in f else []})")
            wanted = {n.decode() if isinstance(n, bytes) else str(n) for n in f[mask_key][()]}
            unknown = wanted.difference(names)
            if unknown:
                raise DatasetError(f"{source}: key {mask_key!r}: lists unknown demos {sorted(unknown)}")
            names = [n for n in names if n in wanted]
        episodes = [read_demo(f["data"][n], n, source, obs_keys) for n in names]
    for ep in episodes:
        validate_episode(ep, source, required_obs=obs_keys or (), image_shapes=image_shapes)
    return episodes


def write_robomimic_hdf5(path, episodes, masks=None, env_args=None):
    """Write episodes as data/demo_0, demo_1, ... in their order.

    masks: {filter_key: [episode names]}, written as mask/<filter_key> with the new demo names."""
    written = {ep.name: f"demo_{i}" for i, ep in enumerate(episodes)}
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs["total"] = int(sum(len(ep) for ep in episodes))
        data.attrs["env_args"] = json.dumps(env_args or {})
        for ep in episodes:
            g = data.create_group(written[ep.name])
            g.attrs.update(ep.attrs)
            g.attrs["num_samples"] = len(ep)
            g.create_dataset("actions", data=ep.actions)
            n = len(ep)
            g.create_dataset("rewards", data=ep.rewards if ep.rewards is not None else np.zeros(n))
            g.create_dataset("dones", data=ep.dones if ep.dones is not None else np.zeros(n))
            g.create_dataset("clicks", data=ep.clicks.astype(np.uint8))
            for key, arr in ep.obs.items():
                g.create_dataset(f"obs/{key}", data=arr)
        for key, names in (masks or {}).items():
            f.create_dataset(f"mask/{key}", data=np.array([written[n].encode() for n in names]))
