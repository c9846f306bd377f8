# Preset search, step 2 (docs/results.md, "Preset search"): step 1's study with one change, one update per
# transition instead of one per two (gradient_steps 4 with 4 envs): twice the gradient updates per env step, which
# makes each env step dearer, since the gradient step takes most of a CPU run's time. The budget is 100k env steps,
# 50k on one disc then 50k on two, chosen to stay near the issue's 30 minutes (measured: 67-68 minutes per run, two
# side by side, docs/results.md); step 1's learning curve at 100k env steps (0.00 success for both methods, with
# half the updates) is the comparison. DAIR and Attention get the same settings, seed and budget; everything else
# is step 1's (`extends` below).
#
#   python -m sb3_dair.study run studies/search_rearrange_utd.yaml            # local Ray, 2 runs side by side
#   python -m sb3_dair.study report studies/search_rearrange_utd.yaml         # tables and curves from the per-run files
#
name: search_rearrange_utd
output_dir: results/search_rearrange_utd
# Methods, seed, training, resources, evaluation, input scale and checkpoints: step 1's, but for gradient_steps.
extends: search_rearrange.yaml

training:
  gradient_steps: 4              # step 1 and cpu_preset(): 2

tasks:
  rearrange_2disc:
    config: point_rearrange
    n_objects: 2
    budget: 100000
    curriculum:
      - {n_objects: 1, steps: 50000}
      - {n_objects: 2, steps: 50000}
    transfer_n_objects: [1, 3, 4]
