# Preset search, step 5 (docs/results.md, "Preset search"): the grid's task (a), budget (150k: 50k on one disc, then
# 100k on two), curriculum and seed 0, with one change, the learning rate: 3e-4 and 3e-3 on either side of the grid's
# 1e-3 (the paper trains with 1e-4). It is the one lever named after step 1
# (docs/results.md) that steps 2-4 left untried. The grid's
# seed-0 DAIR and Attention runs (1e-3) are the comparison. DAIR and Attention get the same settings at each rate;
# everything else is step 1's (`extends` below), with the sparse reward. The four runs go two at a time, the two
# methods of one rate side by side.
#
#   python -m sb3_dair.study run studies/search_rearrange_lr.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_rearrange_lr.yaml   # tables and curves from the per-run files
#
name: search_rearrange_lr
output_dir: results/search_rearrange_lr
# Seed, training, resources, evaluation, input scale and checkpoints: step 1's, but for each method's learning rate.
extends: search_rearrange.yaml

methods:
  dair_lr3e-4:
    algo: dair
    dair_coef: 0.05
    embed_dim: 64
    training: {learning_rate: 3.0e-4}
  attention_lr3e-4:
    algo: dair
    dair_coef: 0.0
    embed_dim: 64
    training: {learning_rate: 3.0e-4}
  dair_lr3e-3:
    algo: dair
    dair_coef: 0.05
    embed_dim: 64
    training: {learning_rate: 3.0e-3}
  attention_lr3e-3:
    algo: dair
    dair_coef: 0.0
    embed_dim: 64
    training: {learning_rate: 3.0e-3}

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 150000
    curriculum:
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 100000}
    transfer_n_objects: [1, 3, 4]
