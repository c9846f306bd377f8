# Preset search, step 9 (docs/results.md, "Preset search"): task (a), two discs, sparse reward, seed 0, with the
# replay buffer of each curriculum stage starting with 40 episodes of the scripted two-robot controller (39 of 40
# solve 2 discs, 40 of 40 one disc, docs/results.md), the lever step 8 tries on task (b). Budget and curriculum are
# step 2's, 100k env steps (1 disc 50k -> 2 discs 50k), so that a run stays near the issue's 30 minutes; the grid's
# schedule is the same up to 100k (its 2-disc stage runs on to 150k), so the grid's seed-0 learning curves at 100k
# are the comparison without demonstrations, and steps 1-5 at 100k on theirs. The demonstrations take 1,200 of the
# 1-disc stage's env steps (30-step episodes) and 2,400 of the 2-disc stage's (60-step episodes). The paper uses none:
# a preset found here is a preset with demonstrations. DAIR and Attention get the same episodes and settings.
#
#   python -m sb3_dair.study run studies/search_rearrange_demonstrations.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_rearrange_demonstrations.yaml   # tables and curves
#
name: search_rearrange_demonstrations
output_dir: results/search_rearrange_demonstrations
# Methods, seed, training, resources, evaluation, input scale and checkpoints: step 1's.
extends: search_rearrange.yaml

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 100000
    curriculum:
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 50000}
    transfer_n_objects: [1, 3, 4]
    demonstrations: 40             # per stage; the grid: none
