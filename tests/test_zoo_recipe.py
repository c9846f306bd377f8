"""The rl_zoo3 traits that docs/zoo.md's recipe for stock rl_zoo3 users rests on, and what the launcher does about them
(the recipe's commands themselves run in tests/test_docs.py)."""

import argparse

import numpy as np
import pytest
import yaml
from rl_zoo3.exp_manager import ExperimentManager

from sb3_dair import cpu_env_kwargs
from sb3_dair.zoo import ZooExperimentManager, register_algos

ENV = "BimanualPointRearrange-v0"


@pytest.fixture(scope="module", autouse=True)
def registered():
    register_algos()


def write_config(path, **entry):
    entry = {"n_timesteps": 100, "policy": "MultiInputPolicy", "n_envs": 1, "learning_starts": 50, **entry}
    path.write_text(yaml.safe_dump({ENV: entry}))
    return str(path)


def manager(cls, tmp_path, config, **kwargs) -> ExperimentManager:
    experiment = cls(argparse.Namespace(), "tqc", ENV, str(tmp_path / "logs"), config=config, **kwargs)
    experiment.setup_experiment()  # rl_zoo3's public entry: hyper-parameters, envs (eval env kwargs) and the model
    return experiment


def test_stock_rl_zoo3_gives_the_eval_env_only_command_line_env_kwargs(tmp_path):
    in_yaml = write_config(tmp_path / "yaml.yml", env_kwargs={"n_objects": 2})
    assert manager(ExperimentManager, tmp_path, in_yaml).eval_env_kwargs == {}  # the default task: 2 discs lost
    command_line = manager(ExperimentManager, tmp_path, write_config(tmp_path / "cli.yml"), env_kwargs={"n_objects": 2})
    assert command_line.eval_env_kwargs == {"n_objects": 2}
    assert manager(ZooExperimentManager, tmp_path, in_yaml).eval_env_kwargs == {"n_objects": 2}  # the launcher's fix


@pytest.mark.parametrize(("cls", "logged"), [(ExperimentManager, False), (ZooExperimentManager, True)])
def test_monitor_logs_is_success_through_the_launcher(tmp_path, cls, logged):
    config = write_config(tmp_path / "tqc.yml")  # no monitor_kwargs
    experiment = manager(cls, tmp_path, config, env_kwargs=cpu_env_kwargs())
    env = experiment.create_envs(1)
    env.reset()
    done = np.array([False])
    while not done[0]:
        _, _, done, infos = env.step(np.array([env.action_space.sample()]))
    assert ("is_success" in infos[0]["episode"]) == logged
    env.close()
    header = (tmp_path / "logs" / "tqc" / f"{ENV}_1" / "0.monitor.csv").read_text().splitlines()[1]
    assert header == ("r,l,t,is_success" if logged else "r,l,t")


def test_the_launcher_keeps_a_config_s_own_monitor_kwargs(tmp_path):
    config = write_config(tmp_path / "tqc.yml", monitor_kwargs="dict(info_keywords=('is_success', 'gripper_distance'))")
    experiment = manager(ZooExperimentManager, tmp_path, config)
    assert experiment.monitor_kwargs == {"info_keywords": ("is_success", "gripper_distance")}
