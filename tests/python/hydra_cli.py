"""Locating and running the built hydra-rt tool from pytest."""
import os
import subprocess

import pytest

from exporter.runtime_cli import hydra_rt_path

HYDRA_RT = hydra_rt_path()

needs_hydra_rt = pytest.mark.skipif(not os.path.exists(HYDRA_RT),
                                    reason=f"{HYDRA_RT} is not built (run scripts/build.sh)")


def hydra_rt(*args):
    return subprocess.run([HYDRA_RT, *map(str, args)], capture_output=True, text=True)
