"""User observation files: an npz with arrays obs/<key> of shape [T, ...].

Frames are uint8 [T, H, W, 3] at the camera's native size, low-dim inputs
float [T, dim]; keys are the checkpoint's observation names. Extra arrays
are ignored. The C++ twin is runtime/io/npz.cc (`hydra-rt run`)."""
import numpy as np

PREFIX = "obs/"


def load_observations(path, cfg):
    """{input name: numpy [T, ...]} for every input of `cfg`; one ValueError lists all problems."""
    with np.load(path) as npz:
        arrays = {k[len(PREFIX):]: npz[k] for k in npz.files if k.startswith(PREFIX)}
    problems, out = [], {}
    for cam in cfg.cameras:
        a = arrays.get(cam.name)
        want = (cam.height, cam.width, 3)
        if a is None:
            problems.append(f"missing {PREFIX}{cam.name} (uint8 [T, {cam.height}, {cam.width}, 3])")
        elif a.dtype != np.uint8 or a.ndim != 4 or a.shape[1:] != want:
            problems.append(f"{PREFIX}{cam.name} is {a.dtype} {list(a.shape)}, "
                            f"expected uint8 [T, {cam.height}, {cam.width}, 3]")
        else:
            out[cam.name] = np.ascontiguousarray(a)
    for d in cfg.low_dim:
        a = arrays.get(d.name)
        if a is None:
            problems.append(f"missing {PREFIX}{d.name} (float [T, {d.dim}])")
        elif a.dtype.kind != "f" or a.ndim != 2 or a.shape[1] != d.dim:
            problems.append(f"{PREFIX}{d.name} is {a.dtype} {list(a.shape)}, "
                            f"expected float [T, {d.dim}]")
        else:
            out[d.name] = np.ascontiguousarray(a, dtype=np.float32)
    ticks = {len(a) for a in out.values()}
    if len(ticks) > 1:
        problems.append(f"arrays disagree on the number of ticks: {sorted(ticks)}")
    if not problems and ticks == {0}:
        problems.append("no ticks")
    if problems:
        raise ValueError(f"observations {path}:\n  " + "\n  ".join(problems))
    return out
