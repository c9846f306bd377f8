"""Smoke, save/load, transfer and misuse tests of sb3_dair.SAC (tiny sizes, sb3-contrib style)."""

import gymnasium as gym
import numpy as np
import pytest
import stable_baselines3 as sb3
import torch as th
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.callbacks import CheckpointCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from sb3_dair import CPU_ENV_ID, SAC, DairPolicy, cpu_env_kwargs, cpu_preset, paper_preset, transfer
from sb3_dair.common.testing import FakeEntityGoalEnv

TINY = dict(embed_dim=8, head_dim=8)
HER = dict(
    replay_buffer_class=HerReplayBuffer, replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future")
)
VARIANTS = {
    "dair": dict(dair_coef=0.05),
    "attention": dict(dair_coef=0.0),
    "shared": dict(dair_coef=0.05, policy_kwargs=dict(share_encoders=True)),
    "scaled": dict(dair_coef=0.05, policy_kwargs=dict(features_extractor_kwargs=dict(input_scale=10.0))),
}


def tiny_model(env, **kwargs):
    policy_kwargs = {**TINY, **kwargs.pop("policy_kwargs", {})}
    kwargs = {"batch_size": 16, "learning_starts": 40, "buffer_size": 1000, **kwargs}
    return SAC("DairPolicy", env, policy_kwargs=policy_kwargs, seed=0, **kwargs)


@pytest.mark.parametrize("vec_env_cls", [DummyVecEnv, SubprocVecEnv])
def test_her_multi_env_smoke(vec_env_cls, tmp_path):
    env = make_vec_env(lambda: FakeEntityGoalEnv(max_steps=10), n_envs=2, vec_env_cls=vec_env_cls)
    model = tiny_model(env, **HER)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(110, callback=CheckpointCallback(50, str(tmp_path)), log_interval=1, progress_bar=True)
    assert model.log_ent_coef.shape == (2,)
    assert model.target_entropies.tolist() == [-2.0, -2.0]
    logged = set((tmp_path / "progress.csv").read_text().splitlines()[0].split(","))
    for key in ("ent_coef", "actor_loss", "critic_loss", "dair_actor", "dair_critic"):
        assert {f"train/{key}", f"train/{key}_0", f"train/{key}_1"} <= logged, key
    env.close()


def test_fixed_ent_coef_and_custom_target_entropy():
    model = tiny_model(FakeEntityGoalEnv(max_steps=10), ent_coef=0.1, target_entropy=-1.0, **HER)
    model.learn(60)
    assert model.ent_coef_tensor.shape == (2,) and model.ent_coef_optimizer is None
    assert model.target_entropies.tolist() == [-1.0, -1.0]


@pytest.mark.parametrize("variant", VARIANTS)
def test_save_load_round_trip(variant, tmp_path):
    env = FakeEntityGoalEnv(max_steps=10)
    model = tiny_model(env, **VARIANTS[variant], **HER)
    model.learn(60)
    obs = {k: np.stack([v] * 4) for k, v in env.observation_space.sample().items()}
    before, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model")
    model.save_replay_buffer(tmp_path / "buffer")
    loaded = SAC.load(tmp_path / "model", env=env)
    after, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(before, after)
    assert loaded.dair_coef == model.dair_coef and loaded.target_entropy == "auto"
    th.testing.assert_close(loaded.log_ent_coef, model.log_ent_coef)
    assert loaded.policy.actor.net.share_encoders == model.policy.actor.net.share_encoders
    assert loaded.actor.features_extractor.input_scale == model.actor.features_extractor.input_scale
    loaded.load_replay_buffer(tmp_path / "buffer")
    assert loaded.replay_buffer.size() == model.replay_buffer.size()
    loaded.learn(20, reset_num_timesteps=False)


@pytest.mark.parametrize("target_m", [1, 3, 8])
def test_transfer_across_object_counts(target_m, tmp_path):
    model = tiny_model(FakeEntityGoalEnv(n_regions=2, max_steps=10), **HER)
    model.learn(50)
    model.save(tmp_path / "m2")
    target_env = FakeEntityGoalEnv(n_regions=target_m, max_steps=10)
    for moved in (transfer(tmp_path / "m2", target_env), SAC.load_transfer(tmp_path / "m2", target_env)):
        obs, _ = target_env.reset(seed=0)
        assert moved.predict(obs)[0].shape == (4,)
        assert moved.get_attention(obs).shape == (1, 2, 2 + target_m)
        for p, q in zip(model.policy.parameters(), moved.policy.parameters(), strict=True):
            th.testing.assert_close(p, q)
    moved.learn(50)  # curriculum: keep training on the new object count


def test_transfer_keeps_the_input_scale(tmp_path):
    model = tiny_model(FakeEntityGoalEnv(n_regions=2, max_steps=10), **VARIANTS["scaled"])
    model.save(tmp_path / "m2")
    target_env = FakeEntityGoalEnv(n_regions=3, max_steps=10)
    moved = transfer(tmp_path / "m2", target_env)
    assert moved.actor.features_extractor.input_scale == 10.0
    assert moved.critic_target.features_extractor.input_scale == 10.0
    obs = {k: np.stack([v] * 2) for k, v in target_env.observation_space.sample().items()}
    unscaled = transfer(tmp_path / "m2", target_env)
    unscaled.actor.features_extractor.input_scale = 1.0
    assert not np.allclose(moved.get_attention(obs), unscaled.get_attention(obs))  # the scale is really applied


@pytest.mark.parametrize(
    ("env_kwargs", "message"),
    [(dict(n_agents=3), "n_robots"), (dict(action_dim=3), "action space")],
)
def test_transfer_rejects_other_tasks(env_kwargs, message, tmp_path):
    model = tiny_model(FakeEntityGoalEnv())
    model.save(tmp_path / "m")
    with pytest.raises(ValueError, match=message):
        transfer(tmp_path / "m", FakeEntityGoalEnv(**env_kwargs))


def test_stock_sac_refuses_dair_policy():
    env = FakeEntityGoalEnv(max_steps=10)
    model = sb3.SAC(DairPolicy, env, policy_kwargs=TINY, learning_starts=10, batch_size=8)
    with pytest.raises(TypeError, match=r"sb3_dair\.SAC"):
        model.learn(30)
    with pytest.raises(ValueError, match="DairPolicy"):
        sb3.SAC("DairPolicy", env)


def test_dair_sac_refuses_other_policies():
    with pytest.raises(TypeError, match="DairPolicy"):
        SAC("MultiInputPolicy", FakeEntityGoalEnv())
    with pytest.raises(ValueError, match="keys"):
        SAC(DairPolicy, "Pendulum-v1")


def test_sac_defaults_are_the_papers():
    model = SAC(DairPolicy, FakeEntityGoalEnv(), policy_kwargs=TINY, buffer_size=100)
    assert (model.learning_rate, model.batch_size, model.gamma, model.dair_coef) == (1e-4, 512, 0.98, 0.05)
    assert paper_preset()["policy_kwargs"]["embed_dim"] == 512


def test_cpu_preset_merges_overrides_into_its_defaults():
    preset = cpu_preset(batch_size=32, policy_kwargs=dict(embed_dim=8))
    assert preset["policy_kwargs"] == dict(
        embed_dim=8, optimizer_kwargs=dict(fused=True), features_extractor_kwargs=dict(input_scale=10.0)
    )
    model = SAC(DairPolicy, FakeEntityGoalEnv(max_steps=10), **{**preset, "learning_starts": 20})
    model.learn(40)
    assert model.batch_size == 32 and model.actor.optimizer.defaults["fused"] is True
    assert model.actor.features_extractor.input_scale == model.critic.features_extractor.input_scale == 10.0


def test_cpu_env_kwargs_merge_scene_overrides_and_set_the_episode_length():
    env_kwargs = cpu_env_kwargs(n_objects=2, scene_kwargs=dict(object_radius=0.15))
    assert env_kwargs["scene_kwargs"] == dict(object_radius=0.15, gripper_init_size=0.1, gripper_init_offset=0.12)
    assert gym.make(CPU_ENV_ID, **env_kwargs).unwrapped.max_episode_steps == 60


@pytest.mark.skipif(not th.cuda.is_available(), reason="needs CUDA")
def test_cuda_smoke():
    model = tiny_model(FakeEntityGoalEnv(max_steps=10), device="cuda", **HER)
    model.learn(60)
    assert model.policy.device.type == "cuda"


def test_load_without_env_keeps_per_agent_temperatures(tmp_path):
    from sb3_dair.common.testing import FakeEntityGoalEnv

    model = SAC(DairPolicy, FakeEntityGoalEnv(), policy_kwargs=dict(embed_dim=8), buffer_size=100)
    model.save(tmp_path / "model")
    loaded = SAC.load(tmp_path / "model")  # no env: nothing may read self.env
    assert loaded.target_entropies.tolist() == model.target_entropies.tolist()
    assert loaded.log_ent_coef.shape == (2,)
