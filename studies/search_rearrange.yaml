# Preset search, step 1 (docs/results.md, "Preset search"): DAIR and Attention with the same budget and seed on task
# (a), the 2-disc Rearrange, with the curriculum 1 -> 2 discs; the learning curve shows where (if anywhere) 0.8 is reached.
#
#   python -m sb3_dair.study run studies/search_rearrange.yaml            # local Ray, 2 runs side by side
#   python -m sb3_dair.study run studies/search_rearrange.yaml --address ray://HEAD:10001   # a Ray cluster
#   python -m sb3_dair.study report studies/search_rearrange.yaml         # tables and curves from the per-run files
#
# Running it again after an interruption resumes every unfinished run from its checkpoint (with its replay buffer)
# and skips the finished ones. Every method gets the same env configuration, env steps, seeds, training settings,
# evaluation and input normalisation (inputs x input_scale in the first layer of every network).
name: search_rearrange
output_dir: results/search_rearrange
seeds: [0]
# Training, resources, evaluation, input scale and checkpoints: cpu_repro's, taken over unchanged.
extends: cpu_repro.yaml

methods:
  dair:
    algo: dair
    dair_coef: 0.05
    embed_dim: 64
  attention:
    algo: dair
    dair_coef: 0.0
    embed_dim: 64

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 250000
    curriculum:
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 200000}
    transfer_n_objects: [1, 3, 4]
