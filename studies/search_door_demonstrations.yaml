# Preset search, step 8 (docs/results.md, "Preset search"): task (b), Push with Door, with the grid's informative
# reward, budget (150k env steps) and seed 0, and one change: the replay buffer starts with 40 episodes of the
# scripted two-robot controller (one point holds the door open, the other pushes the disc through; 22 of 40 succeed),
# 4,000 of the 150k env steps. Steps 6 and 7 left the two levers inside the paper's method that act on task (b)'s
# minimum (the reward, the budget) without a disc through the door; starting from demonstrations was the lever named
# as left outside it. The paper uses none, so a preset found here is a preset with demonstrations and is reported as
# such. DAIR and Attention get the same episodes (the same env seeds) and settings; the grid's seed-0 runs are the
# comparison without them (on another CPU: the same seed and settings, not the same numbers). The count, 40, is the
# scripted pair's measured sample in docs/results.md, fixed before any run.
#
#   python -m sb3_dair.study run studies/search_door_demonstrations.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_door_demonstrations.yaml   # tables and curves from the per-run files
#
name: search_door_demonstrations
output_dir: results/search_door_demonstrations
# Methods, seed, training, resources, evaluation, input scale and checkpoints: step 1's.
extends: search_rearrange.yaml

tasks:
  push_door:
    config: point_push_door        # its informative reward, as in the grid
    budget: 150000                 # the grid's
    demonstrations: 40             # the one change (the grid: none)
