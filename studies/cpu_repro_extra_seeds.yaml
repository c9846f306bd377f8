# More seeds for the grid's DAIR-against-Attention comparison on task (a) (docs/results.md, "Results"): with three
# seeds the grid cannot separate the two on two discs (8 against 3 of 150 episodes), and DAIR's lead after transfer to
# one disc (ahead on all three seeds) is a sign-test p of 0.125. This study runs the grid's DAIR and Attention on task
# (a) only, with every setting of `cpu_repro.yaml` (`extends` below), on seeds after the grid's 0-2. A run's recorded
# settings hold only its own seed, so seeds can be appended here as machine time allows; the finished ones stay valid.
#
# With seed 3, DAIR was ahead after transfer to one disc on all four seeds 0-3 (docs/results.md, "A fourth seed"), a
# lead noticed, not planned. It is tested here on fresh seeds. Fixed on 2026-12-18, before any run of seeds 4-7 had
# been evaluated on one disc (seed 4 was then training; the transfer evaluation runs only when a run finishes):
#   - runs: seeds 4-7 of the two methods below, every setting the grid's;
#   - primary test: deterministic success of the final model evaluated on one disc (the transfer evaluation, 50
#     episodes), the run as the unit, exact one-sided Mann-Whitney U on seeds 4-7 only (4 against 4; the smallest p
#     this design can give is 1/70 = 0.014), alternative: DAIR above Attention, level 0.05;
#   - reported besides, not tested: the same criterion over seeds 0-7, and two-disc success of all seeds.
# Whatever the test gives goes into docs/results.md as it comes out.
#
#   python -m sb3_dair.study run studies/cpu_repro_extra_seeds.yaml      # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/cpu_repro_extra_seeds.yaml   # tables and curves from the per-run files
#
name: cpu_repro_extra_seeds
output_dir: results/cpu_repro_extra_seeds
seeds: [3, 4, 5, 6, 7]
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

# The test fixed in the header above (written into tables.md by the report; decided only when all 8 runs finished).
planned_tests:
  one_disc_transfer:
    task: rearrange_2disc
    metric: success_rate
    evaluated_on: 1
    greater: dair
    than: attention
    seeds: [4, 5, 6, 7]
    level: 0.05
