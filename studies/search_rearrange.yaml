# Preset search, step 1 (docs/results.md, "Preset search"): DAIR and Attention with the same budget and seed on task (a),
# the 2-disc Rearrange, with the curriculum 1 -> 2 discs; the learning curve shows where (if anywhere) 0.8 is reached.
#
#   python -m sb3_dair.study run studies/search_rearrange.yaml            # local Ray, 2 runs side by side
#   python -m sb3_dair.study run studies/search_rearrange.yaml --address ray://HEAD:10001   # a Ray cluster
#   python -m sb3_dair.study report studies/search_rearrange.yaml         # tables and curves from the per-run files
#
# Running it again after an interruption resumes every unfinished run from its checkpoint (with its replay buffer)
# and skips the finished ones. Every method gets the same env configuration, env steps, seeds, training settings,
# evaluation and input normalisation (inputs x input_scale in the first layer of every network).
name: search_rearrange
output_dir: results/search_rearrange
seeds: [0]
# The paper does not say how inputs are normalised; x10 brings table positions (metres) to O(1).
input_scale: 10.0
checkpoint_every: 10000          # env steps between checkpoints (model + replay buffer + run state)

# Shared by every method: cpu_preset()'s settings (sb3_dair/dair/presets.py), 4 envs, 2 updates per vectorised step.
training:
  n_envs: 4
  learning_rate: 1.0e-3
  buffer_size: 200000
  batch_size: 256
  gamma: 0.98
  tau: 0.05
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 2
  her_n_sampled_goal: 4          # HER "future", k = 4 (paper)
  fused_adam: true

# Two runs side by side on a 2-core machine, one torch thread each (the issue's timing condition).
resources:
  num_cpus: 2
  cpus_per_run: 1
  torch_threads: 1
  gpus_per_run: 0
  device: cpu

# Deterministic evaluation on fixed env seeds 100000 + k, the same episodes for every method and run seed.
evaluation:
  episodes: 50                   # final evaluation (and each transfer evaluation)
  deterministic: true
  seed: 100000
  curve_every: 10000             # env steps between learning-curve evaluations
  curve_episodes: 10

methods:
  dair:
    algo: dair
    dair_coef: 0.05
    embed_dim: 64
  attention:
    algo: dair
    dair_coef: 0.0
    embed_dim: 64

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 250000
    curriculum:
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 200000}
    transfer_n_objects: [1, 3, 4]
