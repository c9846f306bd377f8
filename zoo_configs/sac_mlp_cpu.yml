# CPU-sized SAC+MLP baseline (rl_zoo3's "sac"): the settings and task of dair_cpu.yml with a [64, 64]
# MultiInputPolicy on raw (unscaled) observations, as stock SB3 sees them.
BimanualPointRearrange-v0: &sac_mlp_cpu
  n_timesteps: !!float 1.2e5
  n_envs: 4
  policy: MultiInputPolicy
  learning_rate: !!float 1e-3
  gamma: 0.98
  tau: 0.05
  buffer_size: 200000
  batch_size: 256
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 2
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(n_sampled_goal=4, goal_selection_strategy='future')"
  policy_kwargs: "dict(net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  callback:
    - sb3_dair.callbacks.BimanualMetricsCallback
  env_kwargs:  # sb3_dair.cpu_env_kwargs(): 12 cm object circle, points start near the centre, 30 steps per disc
    n_objects: 1
    steps_per_object: 30
    scene_kwargs: {object_radius: 0.12, gripper_init_size: 0.1, gripper_init_offset: 0.12}

# Two mass points push a door open (CPU-cheap Push with Door); budget not yet measured here.
BimanualPointPushDoor-v0:
  <<: *sac_mlp_cpu
  n_timesteps: !!float 1e5
  env_kwargs: {}
