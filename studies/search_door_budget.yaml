# Preset search, step 7 (docs/results.md, "Preset search"): task (b), Push with Door, with the grid's informative
# reward and twice the grid's budget, 300k env steps instead of 150k, the one change; seed 0, DAIR and Attention with
# the same settings. Step 6 (the sparse reward) left both models idle; with the informative reward most of the grid's
# models hold the door open and leave the disc. The learning curve (every 10k steps) shows whether, and where, more
# samples take either method past that minimum to a disc through the door. The grid's seed-0 runs have the same seed
# and settings for 150k steps but are not this run's first half: they ran on another CPU (AVX2 EPYC against this
# search's AVX-512 Xeon), where float results need not agree, and the curves part early (DAIR's at the first
# evaluation, 10k steps; Attention's at 30k).
#
#   python -m sb3_dair.study run studies/search_door_budget.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_door_budget.yaml   # tables and curves from the per-run files
#
name: search_door_budget
output_dir: results/search_door_budget
# Methods, seed, training, resources, evaluation, input scale and checkpoints: step 1's.
extends: search_rearrange.yaml

tasks:
  push_door:
    config: point_push_door        # its informative reward, as in the grid
    budget: 300000                 # the grid: 150000
