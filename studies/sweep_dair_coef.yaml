# Why does or doesn't the DAIR term help? Issue 12 asks for a dair_coef sweep (0.01-0.2) on one task where DAIR does
# not beat Attention. On the 2-disc task (a) both stay near 0 success within the budget (preset search step 1), where
# domination and conflict are read off policies that do not solve the task; this sweep runs the one-disc CPU task
# instead, which DAIR learns within the main job's budget (0.88-0.96 success after 120k steps, README), so that the
# term's effect on domination and conflict is measured on working policies. coef_0 is Attention on it. Everything else
# is cpu_repro's (tests/test_study.py checks it); two seeds (seed 1 was added after
# seed 0 had run; a run's settings hold only its own seed, so the seed-0 results stay valid).
#
#   python -m sb3_dair.study run studies/sweep_dair_coef.yaml   # 10 runs, two side by side; 27-44 min each on 2 cores
#
name: sweep_dair_coef
output_dir: results/sweep_dair_coef
seeds: [0, 1]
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
  coef_0_01:
    algo: dair
    dair_coef: 0.01
    embed_dim: 64
  coef_0_05:
    algo: dair
    dair_coef: 0.05
    embed_dim: 64
  coef_0_1:
    algo: dair
    dair_coef: 0.1
    embed_dim: 64
  coef_0_2:
    algo: dair
    dair_coef: 0.2
    embed_dim: 64

tasks:
  rearrange_1disc:               # the main job's task: bimanual_gym.configs.point_rearrange_kwargs(1)
    config: point_rearrange
    n_objects: 1
    budget: 120000
