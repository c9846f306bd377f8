# Issue 34's long grid on two discs, fixed before its runs: DAIR against Attention (the same networks without the
# DAIR term), seeds 0, 1 and 2, each to 500k gradient updates at the schedule the pilot chose.
#
#   python -m sb3_dair.study run studies/long_rearrange.yaml                 # local Ray, two runs side by side
#   python -m sb3_dair.study run studies/long_rearrange.yaml --seeds 0       # seed 0's two runs first
#   python -m sb3_dair.study report studies/long_rearrange.yaml
#
# Schedule: studies/long_pilot.yaml's decision rule (mean success over the last three learning-curve points) chose
# 0.125 updates per env sample (4 envs x train_freq 2 -> gradient_steps 1, buffer 1M): 4M env samples = 500k
# updates (less 250 per stage: none during each stage's first learning_starts = 1000 samples). The curriculum is the
# pilot's, split as in the paper: 300k samples on 1 disc (a quarter of the pilot's budget: DAIR seed 0 continues the
# pilot's run, so every run gets the stage it had), then 3.7M on 2 discs.
#
# Task, preset and input scale are the grid's task (a) of cpu_repro.yaml exactly (`extends` below): configuration
# point_rearrange with 2 discs (bimanual_gym.configs.point_rearrange_kwargs(2)), cpu_preset() training settings
# (64-d encoders, lr 1e-3, batch 256, gamma 0.98, tau 0.05, learning_starts 1000, HER future k=4, fused Adam,
# 4 envs), input_scale 10, one torch thread per run, two runs side by side.
#
# DAIR seed 0 is the pilot's rearrange_2disc_ups0.125 run going on from its finished state (1.2M samples, 150k
# updates: `continues` below; its checkpoint with its replay buffer when on the machine that ran it, else its
# resume.ckpt, warm). A relative `continues` folder is read against the project of the output folder (--out).
#
# Protocol: a learning-curve point every 50k updates (400k samples; 50 episodes on 2 discs, env seeds 100000+k);
# final evaluation on 200 episodes, then transfer to 1, 3 and 4 discs (200 episodes each); domination, conflict,
# contact, finish steps and goals reached on every evaluation. Checkpoints every 12.5k updates (100k samples; ~0.2 GB
# with the 1M-transition buffer, local only; the slim resume.ckpt is committed).
#
# Planned tests, fixed before the grid's first run and decided only when all six runs have finished: exact one-sided
# Mann-Whitney over the three seeds, DAIR above Attention in final success, and Attention above DAIR in final
# domination (domination is defined over the episodes that touched a disc). With 3 runs against 3 the smallest
# p-value the test can give is 1/20 = 0.05: it is shown at level 0.05 only if every DAIR run beats every Attention
# run (no ties), and never below it.
name: long_rearrange
output_dir: results/long_rearrange
extends: cpu_repro.yaml
seeds: [0, 1, 2]

checkpoint_every: 100000         # 12.5k updates
keep_checkpoints: true           # a longer study may continue these runs

evaluation:
  episodes: 200
  curve_every: 400000            # 50k updates
  curve_episodes: 50

methods:
  dair:
    algo: dair
    dair_coef: 0.05              # paper
    embed_dim: 64                # cpu_preset()
  attention:
    algo: dair
    dair_coef: 0.0               # the same networks without the DAIR term
    embed_dim: 64

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 4000000
    curriculum:
      - {n_objects: 1, steps: 300000}
      - {n_objects: 2, steps: 3700000}
    transfer_n_objects: [1, 3, 4]
    training:
      train_freq: 2              # one update per 2 vectorised steps of 4 envs: 8 samples
      gradient_steps: 1
      buffer_size: 1000000

continues:
  rearrange_2disc/dair/seed0: results/long_pilot/runs/rearrange_2disc_ups0.125/dair/seed0

planned_tests:
  success_higher:
    task: rearrange_2disc
    metric: success_rate
    greater: dair
    than: attention
    seeds: [0, 1, 2]
    level: 0.05
  domination_lower:
    task: rearrange_2disc
    metric: domination_rate
    greater: attention
    than: dair
    seeds: [0, 1, 2]
    level: 0.05
