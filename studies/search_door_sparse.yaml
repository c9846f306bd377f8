# Preset search, step 6 (docs/results.md, "Preset search"): the first step on task (b), Push with Door, trained with the
# sparse reward (1 only for the disc on its goal) instead of the informative one (+1 more for the door held open), the
# one change. Success, and so every criterion and evaluation, is the same: the disc on its goal. The grid's task (b)
# models hold the door open at the end of most evaluation episodes yet never push the disc through (docs/results.md,
# "Do the task (b) models learn half of the task?"), the local minimum the paper names for the informative reward;
# the paper found DAIR and Attention more successful with the sparse reward on its Door and Box tasks. Budget (150k
# env steps on the task directly: it has one object, so no curriculum) and seed are the grid's, so the grid's seed-0
# DAIR and Attention runs of task (b) are the informative-reward comparison. DAIR and Attention get the same
# settings; everything else is step 1's.
#
#   python -m sb3_dair.study run studies/search_door_sparse.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_door_sparse.yaml   # tables and curves from the per-run files
#
name: search_door_sparse
output_dir: results/search_door_sparse
# Methods, seed, training, resources, evaluation, input scale and checkpoints: step 1's.
extends: search_rearrange.yaml

tasks:
  push_door:
    config: point_push_door
    reward_type: sparse            # the grid: the configuration's informative reward
    budget: 150000
