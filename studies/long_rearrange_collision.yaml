# Issue 34's collision-penalty comparison (the paper's Table 2), fixed before its runs: long_rearrange.yaml's grid
# (DAIR against Attention, seeds 0, 1 and 2, 500k updates at 0.125 updates per sample, the same curriculum, protocol
# and settings: `extends` below) with the paper's collision penalty in the training reward: 1.0 is subtracted on every
# step where the two grippers (here the two points) touch. HER keeps each step's info to relabel with it.
#
#   python -m sb3_dair.study run studies/long_rearrange_collision.yaml
#   python -m sb3_dair.study report studies/long_rearrange_collision.yaml
#
# Written when long_rearrange's DAIR seed 0 passed 0.5 success on its learning curve (0.92 at 2.4M samples, 50
# episodes), as issue 34 asks once DAIR reaches 0.5 on a task. Every run starts afresh: no `continues`.
#
# Planned test, fixed before its first run and decided only when all six runs have finished: the paper's claim that
# DAIR keeps a lower conflict rate than Attention with the penalty, as an exact one-sided Mann-Whitney over the three
# seeds on final conflict. With 3 runs against 3 the smallest p-value is 1/20 = 0.05 (see long_rearrange.yaml).
name: long_rearrange_collision
output_dir: results/long_rearrange_collision
extends: long_rearrange.yaml

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 4000000
    curriculum:
      - {n_objects: 1, steps: 300000}
      - {n_objects: 2, steps: 3700000}
    transfer_n_objects: [1, 3, 4]
    collision_penalty: 1.0         # paper: -1.0 reward when the grippers collide
    training:
      train_freq: 2
      gradient_steps: 1
      buffer_size: 1000000

planned_tests:
  conflict_lower:
    task: rearrange_2disc
    metric: conflict_rate
    greater: attention
    than: dair
    seeds: [0, 1, 2]
    level: 0.05
