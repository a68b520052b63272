"""Locating and running the built hydra-rt tool from pytest."""
import os
import subprocess

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("HYDRA_BUILD_DIR", os.path.join(REPO, "build"))
HYDRA_RT = os.path.join(BUILD, "hydra-rt")

needs_hydra_rt = pytest.mark.skipif(not os.path.exists(HYDRA_RT),
                                    reason=f"{HYDRA_RT} is not built (run scripts/build.sh)")


def hydra_rt(*args):
    return subprocess.run([HYDRA_RT, *map(str, args)], capture_output=True, text=True)
