# The CPU-scale reproduction of the paper's comparison (Tables 1-3): DAIR vs Attention vs SAC+MLP (joint and per
# agent) vs MADDPG+MLP, 3 seeds, on two tasks that need or reward two robots.
#
#   python -m sb3_dair.study run studies/cpu_repro.yaml            # local Ray, 2 runs side by side
#   python -m sb3_dair.study run studies/cpu_repro.yaml --address ray://HEAD:10001   # a Ray cluster
#   python -m sb3_dair.study report studies/cpu_repro.yaml         # tables and curves from the per-run files
#
# Running it again after an interruption resumes every unfinished run from its checkpoint (with its replay buffer)
# and skips the finished ones. Every method gets the same env configuration, env steps, seeds, training settings,
# evaluation and input normalisation (inputs x input_scale in the first layer of every network).
name: cpu_repro
output_dir: results/cpu_repro
seeds: [0, 1, 2]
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
    algo: dair                   # sb3_dair.SAC + DairPolicy
    dair_coef: 0.05              # paper
    embed_dim: 64                # cpu_preset()
  attention:
    algo: dair
    dair_coef: 0.0               # the same networks without the DAIR term
    embed_dim: 64
  sac_mlp:
    algo: sac                    # stock SB3 SAC, MultiInputPolicy: one joint actor and critic
    net_arch: [256, 256]
  per_agent_sac_mlp:
    algo: per_agent_sac          # sb3_dair.SAC + PerAgentMlpPolicy: per-robot actor, Q_i(s, a_i), temperature
    net_arch: [256, 256]
  maddpg:
    algo: maddpg                 # sb3_dair.MADDPG: deterministic per-robot actors, centralised critics
    net_arch: [256, 256]
    exploration_noise_std: 0.1
    n_critics: 1
    other_actions: buffer

# The budget is the issue's time limit: 150k env steps is ~30 minutes of a DAIR run on 2 cores (one thread per run,
# two side by side). Preset search step 1 (docs/results.md) found no preset reaching 0.8 on (a) within it, so the grid
# measures the comparison at the 30-minute budget. The same budget for every method.
tasks:
  rearrange_2disc:               # (a) bimanual_gym.configs.point_rearrange_kwargs(2)
    config: point_rearrange
    n_objects: 2
    budget: 150000
    curriculum:                  # DAIR and Attention only (weights carried over); the MLPs train on 2 discs directly
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 100000}
    transfer_n_objects: [1, 3, 4]
  push_door:                     # (b) bimanual_gym.configs.point_push_door_kwargs(): informative reward
    config: point_push_door
    budget: 150000
