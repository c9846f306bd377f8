# The Fetch stretch goal of the reproduction (docs/results.md, "Fetch stretch"): the smallest Fetch setting,
# BimanualRearrange-v0 with one block in the CPU-sized scene of task (a) (bimanual_gym.configs.fetch_rearrange_kwargs),
# DAIR and Attention with the same budget and seed: does either learn it within an hour on 2 cores (one torch thread
# per run, two side by side)? The geometry and the budget were fixed before any training run on the task: the scene is
# (a)'s, the episode the paper's 50 steps per block, and the budget the env steps that a measured probe of DAIR on this
# task ran in an hour (docs/results.md gives the probe). Every other setting is cpu_repro's (`extends` below).
#
#   python -m sb3_dair.study run studies/fetch_stretch.yaml            # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/fetch_stretch.yaml         # tables and curves from the per-run files
#
name: fetch_stretch
output_dir: results/fetch_stretch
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
  fetch_rearrange_1block:
    config: fetch_rearrange
    n_objects: 1
    budget: 200000
    transfer_n_objects: [2]
