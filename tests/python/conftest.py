import os
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if REPO not in sys.path:
    sys.path.insert(0, REPO)


class Sensitive:
    """A sensitive fixture (sensitive_fixtures.py): its policy, episode and the
    float policy's outputs over it, built once per test session."""

    def __init__(self, name, out_dir):
        import torch

        from exporter.reference import record
        from sensitive_fixtures import sensitive_policy, write_episode
        torch.set_num_threads(1)
        self.name = name
        self.policy, self.obs = sensitive_policy(name)
        self.episode = os.path.join(out_dir, name + "_episode.npz")
        write_episode(self.episode, self.obs)
        self.reference = record(self.policy, self.obs)


@pytest.fixture(scope="session")
def sensitive(tmp_path_factory):
    """sensitive(name) -> Sensitive, cached for the session."""
    built = {}

    def get(name):
        if name not in built:
            built[name] = Sensitive(name, tmp_path_factory.mktemp(name))
        return built[name]
    return get
