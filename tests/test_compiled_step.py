"""``SAC(compile=True)``: the compiled gradient step computes the eager step's maths, compiles once per shape and
leaves saving, loading and transfer as they are."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.type_aliases import DictReplayBufferSamples
from test_fast_step import check_step_against_reference, make_model, random_batch
from torch._dynamo.utils import counters

from sb3_dair import SAC, DairPolicy, PerAgentMlpPolicy, cpu_preset, transfer
from sb3_dair.common.testing import FakeEntityGoalEnv
from sb3_dair.dair.step import planned_updates

#: CUDA too where there is a GPU (benchmarks/gpu_check.sh runs these tests there)
DEVICES = ["cpu", *(["cuda"] if th.cuda.is_available() else [])]


def compiled_graphs() -> int:
    """Graphs dynamo has compiled in this process so far."""
    return counters["stats"]["unique_graphs"]


def test_compiled_step_matches_reference():
    # The reference comparison of tests/test_fast_step.py (float32 tolerance) on the compiled step.
    model = make_model(n_regions=3, share_encoders=False, dair_coef=0.05)
    model.compile = True
    check_step_against_reference(model, n_regions=3)


def as_float64(model: SAC) -> SAC:
    model.policy.double()
    tokens = model.actor.tokens  # SB3's preprocessing casts observations to float32: cast the tokens back up
    model.actor.tokens = lambda obs: tuple(token.double() for token in tokens(obs))
    model.log_ent_coef.data = model.log_ent_coef.data.double()
    model.target_entropies = model.target_entropies.double()
    return model


def float64_batch(batch: DictReplayBufferSamples, device: str) -> DictReplayBufferSamples:
    def double(value):
        if value is None:  # no n-step discounts
            return None
        if isinstance(value, dict):
            return {k: v.to(device, th.float64) for k, v in value.items()}
        return value.to(device, th.float64)

    return DictReplayBufferSamples(*(double(value) for value in batch))


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("policy", [DairPolicy, PerAgentMlpPolicy])
def test_compiled_step_equals_eager_in_float64(policy, device):
    env = FakeEntityGoalEnv(n_agents=2, n_regions=2)
    generator = np.random.default_rng(0)
    batches = [float64_batch(random_batch(env, 64, generator), device) for _ in range(10)]

    policy_kwargs = dict(embed_dim=16) if policy is DairPolicy else dict(net_arch=[32, 32])

    def run(compile: bool) -> tuple[dict[str, th.Tensor], SAC, list[dict[str, th.Tensor]]]:
        model = as_float64(SAC(policy, env, learning_starts=0, buffer_size=100, seed=1, compile=compile,
                               learning_rate=1e-3, policy_kwargs=policy_kwargs, device=device))  # fmt: skip
        initial = {name: value.clone() for name, value in model.policy.state_dict().items()}
        th.manual_seed(5)
        return initial, model, [model._gradient_step(batch) for batch in batches]

    initial, eager, eager_logs = run(compile=False)
    _, fast, fast_logs = run(compile=True)
    for name, param in fast.policy.state_dict().items():
        assert param.dtype == th.float64
        th.testing.assert_close(param, eager.policy.state_dict()[name], rtol=0, atol=1e-10, msg=name)
    th.testing.assert_close(fast.log_ent_coef, eager.log_ent_coef, rtol=0, atol=1e-10)
    assert eager_logs[-1].keys() == fast_logs[-1].keys()
    for key in eager_logs[-1]:
        th.testing.assert_close(fast_logs[-1][key], eager_logs[-1][key], rtol=0, atol=1e-10, msg=key)
    # The ten updates moved the weights: the comparison is not between two untouched initialisations.
    moved = [name for name, value in initial.items() if not th.equal(fast.policy.state_dict()[name], value)]
    assert len(moved) > len(initial) // 2


def test_no_recompilation_within_a_run(tmp_path):
    # A curriculum-like life of one model: train, evaluate, save, load, train, then transfer to another object
    # count. Only a new object count compiles new graphs (its batch shapes are new), once.
    env = gym.make("BimanualPointRearrange-v0", n_objects=1, max_episode_steps=10)
    preset = cpu_preset(batch_size=32, learning_starts=40, buffer_size=2_000, policy_kwargs=dict(embed_dim=16))
    model = SAC(DairPolicy, env, seed=0, **{**preset, "compile": True})
    model.learn(60)
    before = compiled_graphs()
    model.learn(40, reset_num_timesteps=False)  # a partial train_freq cycle and the same batch shapes
    model.predict(env.observation_space.sample(), deterministic=True)  # rollout batch: eager
    model.save(tmp_path / "model.zip")
    loaded = SAC.load(tmp_path / "model.zip", env=env)
    assert loaded.compile
    loaded.learning_starts = 0
    loaded.replay_buffer = model.replay_buffer
    loaded.learn(40)
    assert compiled_graphs() == before, "recompiled within a run"

    two_discs = gym.make("BimanualPointRearrange-v0", n_objects=2, max_episode_steps=10)
    moved = transfer(str(tmp_path / "model.zip"), two_discs)
    assert moved.compile
    moved.learning_starts = 40
    moved.learn(60)
    after_transfer = compiled_graphs()
    assert after_transfer > before  # the new object count compiled its shapes
    moved.learn(60, reset_num_timesteps=False)
    assert compiled_graphs() == after_transfer, "recompiled after the new object count's first step"


def test_compile_switch_survives_save_and_load(tmp_path):
    env = FakeEntityGoalEnv(n_agents=2, n_regions=2)
    model = SAC(DairPolicy, env, learning_starts=0, buffer_size=100, batch_size=8, seed=0, compile=True,
                policy_kwargs=dict(embed_dim=8))  # fmt: skip
    model.save(tmp_path / "fast.zip")
    eager = SAC.load(tmp_path / "fast.zip", env=env, compile=False)
    assert not eager.compile
    observation = env.observation_space.sample()
    np.testing.assert_array_equal(eager.predict(observation, deterministic=True)[0],
                                  model.predict(observation, deterministic=True)[0])  # fmt: skip
    eager.save(tmp_path / "eager.zip")
    assert not SAC.load(tmp_path / "eager.zip", env=env).compile
    assert SAC.load(tmp_path / "eager.zip", env=env, compile=True).compile
    with pytest.raises(TypeError, match="compile must be True, False or 'auto'"):
        SAC.load(tmp_path / "eager.zip", env=env, compile="yes").learn(1)


def test_compile_must_be_a_flag():
    env = FakeEntityGoalEnv(n_agents=2, n_regions=1)
    with pytest.raises(TypeError, match="compile must be True, False or 'auto'"):
        SAC(DairPolicy, env, compile="yes")


def test_auto_compiles_long_learn_calls_only():
    env = gym.make("BimanualPointRearrange-v0", n_objects=1, max_episode_steps=10)
    model = SAC(DairPolicy, env, seed=0, **cpu_preset(policy_kwargs=dict(embed_dim=8)))
    assert model.compile == "auto"
    assert planned_updates(model, 100) == 0  # all before learning_starts
    # one env (train_freq 1, gradient_steps 2): 2 updates per env step past learning_starts
    assert planned_updates(model, 11_000) == 20_000
    model.learn(1_100)
    assert not model.compiled_step  # 200 updates: eager
    model._setup_learn(12_000)
    assert model.compiled_step
    mlp = SAC(PerAgentMlpPolicy, env, seed=0, compile="auto", learning_starts=1_000, gradient_steps=2,
              policy_kwargs=dict(net_arch=[8]))  # fmt: skip
    mlp._setup_learn(12_000)
    assert not mlp.compiled_step  # measured slower compiled: auto leaves it eager
    mlp.compile = True
    assert mlp.compiled_step
