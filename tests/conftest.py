import contextlib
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


import gymnasium as gym  # noqa: E402
import pytest  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402

import bimanual_gym  # noqa: E402, F401
from sb3_dair import SAC as DairSAC  # noqa: E402
from sb3_dair.maddpg import MADDPG  # noqa: E402

ENV = "BimanualPointRearrange-v0"
ENV_ARGS = ["--env", ENV, "--env-kwargs", "n_objects=1", "max_episode_steps=8"]


@pytest.fixture(scope="session")
def tiny_models(tmp_path_factory):
    """Saved models trained for 30 steps on one-object PointRearrange: ``{algo: path}``."""
    folder = tmp_path_factory.mktemp("models")
    env = gym.make(ENV, n_objects=1, max_episode_steps=8)
    common = dict(learning_starts=20, batch_size=8, buffer_size=100, seed=0, device="cpu")
    models = {
        "dair": DairSAC("DairPolicy", env, policy_kwargs=dict(embed_dim=8, head_dim=8), **common),
        "sac": SAC("MultiInputPolicy", env, policy_kwargs=dict(net_arch=[8]), **common),
        "maddpg": MADDPG("MultiInputPolicy", env, policy_kwargs=dict(net_arch=[8]), **common),
    }
    paths = {}
    for algo, model in models.items():
        model.learn(30)
        paths[algo] = folder / f"{algo}.zip"
        model.save(paths[algo])
    return paths


@pytest.fixture
def torch_threads():
    """``with torch_threads(n):`` runs a block with ``n`` torch threads and restores the suite's count after: the one
    place besides the line above where a test changes torch's thread count."""

    @contextlib.contextmanager
    def use(n: int):
        previous = torch.get_num_threads()
        torch.set_num_threads(n)
        try:
            yield
        finally:
            torch.set_num_threads(previous)

    return use
