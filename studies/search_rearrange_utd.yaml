# Preset search, step 2 (docs/results.md, "Preset search"): step 1's study with one change, one update per
# transition instead of one per two (gradient_steps 4 with 4 envs): twice the gradient updates per env step, which
# makes each env step dearer, since the gradient step takes most of a CPU run's time. The budget is 100k env steps,
# 50k on one disc then 50k on two, chosen to stay near the issue's 30 minutes (measured: 67-68 minutes per run, two
# side by side, docs/results.md); step 1's learning curve at 100k env steps (0.00 success for both methods, with
# half the updates) is the comparison. DAIR and Attention get the same settings, seed and budget; tests/test_study.py
# checks that nothing else differs from step 1.
#
#   python -m sb3_dair.study run studies/search_rearrange_utd.yaml            # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_rearrange_utd.yaml         # tables and curves from the per-run files
#
name: search_rearrange_utd
output_dir: results/search_rearrange_utd
seeds: [0]
# The paper does not say how inputs are normalised; x10 brings table positions (metres) to O(1).
input_scale: 10.0
checkpoint_every: 10000          # env steps between checkpoints (model + replay buffer + run state)

# Shared by every method: cpu_preset()'s settings (sb3_dair/dair/presets.py), 4 envs, but 4 updates per vectorised step.
training:
  n_envs: 4
  learning_rate: 1.0e-3
  buffer_size: 200000
  batch_size: 256
  gamma: 0.98
  tau: 0.05
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 4              # step 1 and cpu_preset(): 2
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
    budget: 100000
    curriculum:
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 50000}
    transfer_n_objects: [1, 3, 4]
