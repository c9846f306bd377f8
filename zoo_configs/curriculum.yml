# Curriculum over the number of objects (paper section 5.3, appendix Table 4), for DAIR and Attention:
#   python -m sb3_dair.curriculum --algo dair --env BimanualRearrange-v0 --conf-file zoo_configs/dair.yml \
#     --curriculum zoo_configs/curriculum.yml -f logs/curriculum
# Each stage trains n_timesteps samples (or until the rolling training success rate reaches success_threshold), then
# its weights are carried to the next stage (sb3_dair.transfer). Stage keys: see sb3_dair.curriculum.Stage.
BimanualRearrange-v0:
  eval_episodes: 100
  stages:
    - {n_objects: 1, n_timesteps: !!float 1e6}
    - {n_objects: 2, n_timesteps: !!float 3e6}
    - {n_objects: 3, n_timesteps: !!float 5e6}

BimanualStackTower-v0:
  eval_episodes: 100
  stages:
    - {n_objects: 1, n_timesteps: !!float 2e6}
    - {n_objects: 2, n_timesteps: !!float 6e6}
    - {n_objects: 3, n_timesteps: !!float 9e6}
