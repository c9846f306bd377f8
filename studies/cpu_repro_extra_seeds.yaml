# More seeds for the grid's DAIR-against-Attention comparison on task (a) (docs/results.md, "Results"): with three
# seeds the grid cannot separate the two on two discs (8 against 3 of 150 episodes), and DAIR's lead after transfer to
# one disc (ahead on all three seeds) is a sign-test p of 0.125. This study runs the grid's DAIR and Attention on task
# (a) only, with every setting of `cpu_repro.yaml` (`extends` below), on seeds after the grid's 0-2. A run's recorded
# settings hold only its own seed, so seeds can be appended here as machine time allows; the finished ones stay valid.
#
#   python -m sb3_dair.study run studies/cpu_repro_extra_seeds.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/cpu_repro_extra_seeds.yaml   # tables and curves from the per-run files
#
name: cpu_repro_extra_seeds
output_dir: results/cpu_repro_extra_seeds
seeds: [3, 4]
# Training, resources, evaluation, input scale and checkpoints: the grid's.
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
    budget: 150000
    curriculum:
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 100000}
    transfer_n_objects: [1, 3, 4]
