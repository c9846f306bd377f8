# A confirmatory test of the dair_coef sweep's lead. On one disc the sweep's two Attention runs (coef 0) solved 0.82
# and 0.68, below all eight runs with the term (docs/results.md, "The dair_coef sweep"); that comparison was not
# planned, so it is tested here on fresh seeds. Fixed before any of these runs started (2026-12-17):
#   - runs: Attention (coef 0) and the paper's coefficient 0.05, seeds 2-5, everything else the sweep's settings
#     (tests/test_study.py checks it);
#   - primary test: final deterministic success, the run as the unit, exact one-sided Mann-Whitney U on seeds 2-5
#     only (4 against 4; the smallest p this design can give is 1/70 = 0.014), alternative: 0.05 above 0, level 0.05;
#   - reported besides, not tested: seeds 0-5 pooled with the sweep's runs, and domination / conflict of both.
# Whatever the test gives goes into docs/results.md as it comes out.
#
#   python -m sb3_dair.study run studies/confirm_dair_coef.yaml   # 8 runs, two side by side; ~30 min each on 2 cores
#
name: confirm_dair_coef
output_dir: results/confirm_dair_coef
seeds: [2, 3, 4, 5]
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
  coef_0:
    algo: dair
    dair_coef: 0.0
    embed_dim: 64
  coef_0_05:
    algo: dair
    dair_coef: 0.05
    embed_dim: 64

tasks:
  rearrange_1disc:               # the main job's task: bimanual_gym.configs.point_rearrange_kwargs(1)
    config: point_rearrange
    n_objects: 1
    budget: 120000

# The test fixed in the header above (written into tables.md by the report; decided only when all 8 runs finished).
planned_tests:
  success_with_term:
    task: rearrange_1disc
    metric: success_rate
    greater: coef_0_05
    than: coef_0
    seeds: [2, 3, 4, 5]
    level: 0.05
