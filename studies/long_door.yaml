# Issue 34's long grid on the door task, fixed before its runs: DAIR against Attention, seeds 0, 1 and 2, each to
# 500k gradient updates at the schedule studies/long_pilot.yaml chose (0.125 updates per env sample, buffer 1M).
# Started when two run slots are free of studies/long_rearrange.yaml.
#
#   python -m sb3_dair.study run studies/long_door.yaml
#   python -m sb3_dair.study report studies/long_door.yaml
#
# Task: the grid's task (b) of cpu_repro.yaml (configuration point_push_door: BimanualPointPushDoor-v0, one point
# holds the spring-loaded door's tab open, the other pushes the disc through) with the sparse reward, the paper's
# better setting for Attention and DAIR (its Figure 2 and Section 5.1, "DAIR and Attention achieve better success
# rate in the sparse reward setting"; here search_door_sparse.yaml), instead of the grid's informative one.
# Preset, input scale and resources are cpu_repro.yaml's (`extends` below): cpu_preset() training settings,
# input_scale 10, one torch thread per run, two runs side by side. 4M env samples = 500k updates (less 250:
# none during the first learning_starts = 1000 samples), no curriculum (one disc).
#
# Protocol as in long_rearrange.yaml: a learning-curve point every 50k updates (400k samples, 50 episodes, env seeds
# 100000+k), final evaluation on 200 episodes, domination, conflict, contact, finish steps and goals reached on
# every evaluation, checkpoints every 12.5k updates (the slim resume.ckpt committed).
#
# Planned tests, fixed before the first run, decided when all six runs have finished: exact one-sided Mann-Whitney
# over the three seeds, DAIR above Attention in final success, Attention above DAIR in final domination (over the
# episodes that touched the disc or the door). 3 against 3 gives p >= 1/20 = 0.05: shown at level 0.05 only if every
# DAIR run beats every Attention run.
name: long_door
output_dir: results/long_door
extends: cpu_repro.yaml
seeds: [0, 1, 2]

checkpoint_every: 100000         # 12.5k updates
keep_checkpoints: true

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
    dair_coef: 0.0
    embed_dim: 64

tasks:
  push_door:
    config: point_push_door
    reward_type: sparse
    budget: 4000000
    training:
      train_freq: 2              # one update per 2 vectorised steps of 4 envs: 8 samples
      gradient_steps: 1
      buffer_size: 1000000

planned_tests:
  success_higher:
    task: push_door
    metric: success_rate
    greater: dair
    than: attention
    seeds: [0, 1, 2]
    level: 0.05
  domination_lower:
    task: push_door
    metric: domination_rate
    greater: attention
    than: dair
    seeds: [0, 1, 2]
    level: 0.05
