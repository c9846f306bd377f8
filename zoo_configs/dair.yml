# DAIR (ICLR 2022) at the paper's hyper-parameters (section 5, appendix B): Adam lr 1e-4, gamma 0.98, buffer 1e6,
# batch 512, HER `future` with k=4, an update after every two episodes. Paper scale is GPU work; dair_cpu.yml runs on
# CPUs. Update schedule: train_freq [2, episode] with 40 gradient steps, the n_batches=40 per two-episode cycle of the
# HER baselines whose replay setting the paper follows (docs/zoo.md explains the choice). Inputs x10 as in
# sb3_dair.paper_preset (the paper does not say how inputs are normalised).
# Stack Tower and Rearrange are trained with the curriculum of Table 4 (curriculum.yml, python -m sb3_dair.curriculum);
# their entries here are the first stage (one object, informative reward).
BimanualRearrange-v0: &dair
  n_timesteps: !!float 1e6
  policy: DairPolicy
  dair_coef: 0.05
  learning_rate: !!float 1e-4
  gamma: 0.98
  buffer_size: 1000000
  batch_size: 512
  train_freq: [2, episode]
  gradient_steps: 40
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(n_sampled_goal=4, goal_selection_strategy='future')"
  policy_kwargs: "dict(embed_dim=512, features_extractor_kwargs=dict(input_scale=10.0))"
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  callback:
    - sb3_dair.callbacks.BimanualMetricsCallback
  env_kwargs:
    n_objects: 1
    reward_type: informative

BimanualStackTower-v0:
  <<: *dair
  n_timesteps: !!float 2e6

BimanualPointRearrange-v0:
  <<: *dair
  env_kwargs:
    n_objects: 2

# Open Box and Place, Push with Door: 10M samples (appendix B); Adjust Bar: the same budget (the paper gives none).
# Default sparse reward; the informative setting is --env-kwargs reward_type:"'informative'".
BimanualOpenBoxPlace-v0: &dair_10m
  <<: *dair
  n_timesteps: !!float 1e7
  env_kwargs: {}

BimanualPushDoor-v0: *dair_10m

BimanualAdjustBar-v0: *dair_10m

BimanualPointPushDoor-v0:
  <<: *dair
  n_timesteps: !!float 1e6
  env_kwargs: {}
