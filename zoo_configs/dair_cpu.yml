# CPU-sized DAIR (sb3_dair.cpu_preset, docs/dair.md): the two-mass-point Rearrange with one disc, 4 envs, one gradient
# step per vectorised step, 64-d encoders, batch 256, lr 1e-3, tau 0.05, fused Adam. About 60k samples reach high
# success on 2 CPU cores; the curriculum over discs is curriculum_cpu.yml.
BimanualPointRearrange-v0: &dair_cpu
  n_timesteps: !!float 6e4
  n_envs: 4
  policy: DairPolicy
  dair_coef: 0.05
  learning_rate: !!float 1e-3
  gamma: 0.98
  tau: 0.05
  buffer_size: 200000
  batch_size: 256
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 1
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(n_sampled_goal=4, goal_selection_strategy='future')"
  policy_kwargs: "dict(embed_dim=64, optimizer_kwargs=dict(fused=True))"
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  callback:
    - sb3_dair.callbacks.BimanualMetricsCallback
  env_kwargs:
    n_objects: 1

# Two mass points push a door open (CPU-cheap Push with Door); budget not yet measured here.
BimanualPointPushDoor-v0:
  <<: *dair_cpu
  n_timesteps: !!float 1e5
  env_kwargs: {}
