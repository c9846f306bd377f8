import os

os.environ.setdefault("MUJOCO_GL", "egl")

import torch

# pytest -n 2 runs one process per core: torch's default of one thread per core in each would oversubscribe the CPU
# (measured: a test file took 6 min 44 s instead of 17 s beside another process).
torch.set_num_threads(1)

from hypothesis import settings  # noqa: E402

# The property tests draw the same examples on every run (a CI failure reproduces, no example database is written).
settings.register_profile("deterministic", derandomize=True, database=None)
settings.load_profile("deterministic")
