"""One rank of the data-parallel test: launched by torchrun from test_distributed.py.

Trains the tiny synthetic-task policy through models.train.train (which joins
the process group from torchrun's environment) and saves this rank's final
weights and its per-step local losses to OUT/rank<r>.pt."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

import torch  # noqa: E402

from models.synthetic_demos import make_demos, task_config  # noqa: E402
from models.train import TrainOptions, train  # noqa: E402

if __name__ == "__main__":
    torch.set_num_threads(1)
    out = sys.argv[1]
    policy, history = train(task_config(hidden=16), make_demos(4, seed=0),
                            TrainOptions(steps=5, batch_size=4, lr=1e-3, seed=0, log_every=10 ** 9))
    rank = torch.distributed.get_rank()
    torch.save({"state_dict": policy.state_dict(), "world": torch.distributed.get_world_size(),
                "losses": [h["losses"]["total"] for h in history]},
               os.path.join(out, f"rank{rank}.pt"))
    torch.distributed.destroy_process_group()
