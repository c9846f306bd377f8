# CPU-sized curriculum on the two-mass-point Rearrange (with zoo_configs/dair_cpu.yml or attention_cpu.yml, whose
# env_kwargs give the CPU-sized task; each stage sets n_objects): a stage ends at its budget or as soon as the last 100
# training episodes succeed at 90%. Stage 1 is the measured single-disc budget; stages 2 and 3 are not yet measured.
BimanualPointRearrange-v0:
  eval_episodes: 50
  stages:
    - {n_objects: 1, n_timesteps: !!float 1.2e5, success_threshold: 0.9}
    - {n_objects: 2, n_timesteps: !!float 2e5, success_threshold: 0.9}
    - {n_objects: 3, n_timesteps: !!float 4e5}
