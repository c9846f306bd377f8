# A tiny study that runs end to end in a few minutes on one core: checks the machinery, not the methods.
# python -m sb3_dair.study run studies/smoke.yaml
name: smoke
output_dir: results/smoke
seeds: [0, 1]
input_scale: 10.0
checkpoint_every: 200
training:
  n_envs: 2
  buffer_size: 5000
  batch_size: 64
  learning_starts: 200
  gradient_steps: 1
resources:
  num_cpus: 2
  cpus_per_run: 1
  torch_threads: 1
evaluation:
  episodes: 3
  seed: 100000
  curve_every: 200
  curve_episodes: 2
methods:
  dair: {algo: dair, dair_coef: 0.05, embed_dim: 16}
  sac_mlp: {algo: sac, net_arch: [32, 32]}
tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 600
    curriculum:
      - {n_objects: 1, steps: 200}
      - {n_objects: 2, steps: 400}
    transfer_n_objects: [1, 3]
