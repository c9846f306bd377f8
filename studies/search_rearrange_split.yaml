# Preset search, step 4 (docs/results.md, "Preset search"): the grid's task (a), budget and seed 0 with one change, the
# curriculum split: 100k env steps on one disc, then 50k on two (the grid: 50k, then 100k). On the sweep's learning
# curves one disc first reaches 0.8 after 50-80k env steps, so the grid's 2-disc stage starts from a 1-disc policy
# that is usually not learnt yet; this step starts it from one that usually is, at the price of half the 2-disc steps.
# The grid's seed-0 DAIR and Attention runs are the comparison. DAIR and Attention get the same settings; everything
# else is step 1's (`extends` below), with the sparse reward.
#
#   python -m sb3_dair.study run studies/search_rearrange_split.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_rearrange_split.yaml   # tables and curves from the per-run files
#
name: search_rearrange_split
output_dir: results/search_rearrange_split
# Methods, seed, training, resources, evaluation, input scale and checkpoints: step 1's.
extends: search_rearrange.yaml

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 150000
    curriculum:
      - {n_objects: 1, steps: 100000}   # the grid: 50000
      - {n_objects: 2, steps: 50000}    # the grid: 100000
    transfer_n_objects: [1, 3, 4]
