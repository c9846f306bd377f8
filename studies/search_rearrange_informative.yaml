# Preset search, step 3 (docs/results.md, "Preset search"): task (a) trained with the informative reward (+1 per disc
# on its goal) instead of the sparse one (1 only when both discs are on their goals), the one change. Success, and so
# every criterion and evaluation, is the same as before: both discs on their goals. The failed two-disc episodes of
# the grid and of steps 1-2 mostly end with neither disc placed ("Are the failures near misses?"), so a reward that
# credits one disc is the lever this step tries; the paper found the sparse reward better for DAIR at its 10M samples.
# With one disc the two rewards are the same, so the 1-disc stage is unchanged. Budget, curriculum and seed are the
# grid's (150k env steps: 50k on 1 disc, then 100k on 2; seed 0), so the grid's seed-0 DAIR and Attention runs are the
# sparse-reward comparison. DAIR and Attention get the same settings; everything else is step 1's (`extends` below).
#
#   python -m sb3_dair.study run studies/search_rearrange_informative.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_rearrange_informative.yaml   # tables and curves from the per-run files
#
name: search_rearrange_informative
output_dir: results/search_rearrange_informative
# Methods, seed, training, resources, evaluation, input scale and checkpoints: step 1's.
extends: search_rearrange.yaml

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    reward_type: informative       # steps 1-2 and the grid: the configuration's sparse reward
    budget: 150000
    curriculum:
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 100000}
    transfer_n_objects: [1, 3, 4]
