# MADDPG+MLP baseline of the DAIR paper (sb3_dair.maddpg.MADDPG, zoo name "maddpg", [256, 256, 256] networks), at the paper's
# hyper-parameters (see dair.yml for the update schedule). An MLP input has a fixed number of objects, so there is no
# curriculum: Stack Tower and Rearrange train directly with 3 objects on the curriculum's total budget of Table 4
# (2+6+9 = 17M and 1+3+5 = 9M samples), as in the paper's section 5.3. maddpg_cpu.yml runs on CPUs.
BimanualRearrange-v0: &maddpg
  n_timesteps: !!float 9e6
  policy: MultiInputPolicy
  learning_rate: !!float 1e-4
  gamma: 0.98
  buffer_size: 1000000
  batch_size: 512
  train_freq: [2, episode]
  gradient_steps: 40
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(n_sampled_goal=4, goal_selection_strategy='future')"
  policy_kwargs: "dict(net_arch=[256, 256, 256])"
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  callback:
    - sb3_dair.callbacks.BimanualMetricsCallback
  env_kwargs:
    n_objects: 3
    reward_type: informative

BimanualStackTower-v0:
  <<: *maddpg
  n_timesteps: !!float 17e6

BimanualPointRearrange-v0:
  <<: *maddpg
  n_timesteps: !!float 1e6
  env_kwargs:
    n_objects: 2

# Open Box and Place, Push with Door: 10M samples (appendix B); Adjust Bar: the same budget (the paper gives none).
# Default sparse reward; the informative setting is --env-kwargs reward_type:"'informative'".
BimanualOpenBoxPlace-v0: &maddpg_10m
  <<: *maddpg
  n_timesteps: !!float 1e7
  env_kwargs: {}

BimanualPushDoor-v0: *maddpg_10m

BimanualAdjustBar-v0: *maddpg_10m

BimanualPointPushDoor-v0:
  <<: *maddpg
  n_timesteps: !!float 1e6
  env_kwargs: {}
