"""Read or write either layout by path, and convert between them.

A path ending in .hdf5 / .h5 is robomimic's layout; anything else is a
directory of the authors' per-episode npz files.

    python3 -m models.datasets.convert demos.hdf5 demos_npz/ [--filter-key train]
    python3 -m models.datasets.convert demos_npz/ demos.hdf5 [--valid-fraction 0.1]
"""
import argparse
import errno
import os

from models.datasets.episode_npz import read_episode_npz, write_episode_npz
from models.datasets.robomimic_hdf5 import read_robomimic_hdf5, write_robomimic_hdf5


def is_hdf5(path):
    return str(path).endswith((".hdf5", ".h5"))


def read_dataset(path, filter_key=None, obs_keys=None, image_shapes=None):
    if not os.path.exists(path):
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), str(path))
    if is_hdf5(path):
        return read_robomimic_hdf5(path, filter_key, obs_keys, image_shapes)
    if filter_key is not None:
        raise ValueError(f"{path}: filter keys exist only in the HDF5 layout")
    return read_episode_npz(path, obs_keys, image_shapes)


def split_masks(episodes, valid_fraction):
    """mask/train and mask/valid: the last valid_fraction of the episodes are held out."""
    n_valid = int(round(len(episodes) * valid_fraction))
    names = [ep.name for ep in episodes]
    return {"train": names[:len(names) - n_valid], "valid": names[len(names) - n_valid:]}


def write_dataset(path, episodes, valid_fraction=None):
    if is_hdf5(path):
        masks = split_masks(episodes, valid_fraction) if valid_fraction is not None else None
        write_robomimic_hdf5(path, episodes, masks=masks)
    else:
        if valid_fraction is not None:
            raise ValueError(f"{path}: train/valid masks exist only in the HDF5 layout")
        write_episode_npz(path, episodes)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source")
    p.add_argument("dest")
    p.add_argument("--filter-key", help="HDF5 source: convert only the demos in mask/<key>")
    p.add_argument("--valid-fraction", type=float,
                   help="HDF5 dest: write mask/train and mask/valid (last fraction held out)")
    args = p.parse_args(argv)
    episodes = read_dataset(args.source, filter_key=args.filter_key)
    write_dataset(args.dest, episodes, valid_fraction=args.valid_fraction)
    print(f"{args.source} -> {args.dest}: {len(episodes)} demos, "
          f"{sum(len(ep) for ep in episodes)} steps")


if __name__ == "__main__":
    main()
