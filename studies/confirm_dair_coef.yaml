# A confirmatory test of the dair_coef sweep's lead. On one disc the sweep's two Attention runs (coef 0) solved 0.82
# and 0.68, below all eight runs with the term (docs/results.md, "The dair_coef sweep"); that comparison was not
# planned, so it is tested here on fresh seeds. Fixed before any of these runs started (2026-12-17):
#   - runs: Attention (coef 0) and the paper's coefficient 0.05, seeds 2-5, everything else the sweep's settings
#     (`extends` below);
#   - primary test: final deterministic success, the run as the unit, exact one-sided Mann-Whitney U on seeds 2-5
#     only (4 against 4; the smallest p this design can give is 1/70 = 0.014), alternative: 0.05 above 0, level 0.05;
#   - reported besides, not tested: seeds 0-5 pooled with the sweep's runs, and domination / conflict of both.
# Whatever the test gives goes into docs/results.md as it comes out.
#
#   python -m sb3_dair.study run studies/confirm_dair_coef.yaml   # 8 runs, two side by side; ~30 min each on 2 cores
#
name: confirm_dair_coef
output_dir: results/confirm_dair_coef
seeds: [2, 3, 4, 5]
# Training, resources, evaluation, input scale, checkpoints and the task: the sweep's, taken over unchanged.
extends: sweep_dair_coef.yaml

methods:
  coef_0:
    algo: dair
    dair_coef: 0.0
    embed_dim: 64
  coef_0_05:
    algo: dair
    dair_coef: 0.05
    embed_dim: 64

# The test fixed in the header above (written into tables.md by the report; decided only when all 8 runs finished).
planned_tests:
  success_with_term:
    task: rearrange_1disc
    metric: success_rate
    greater: coef_0_05
    than: coef_0
    seeds: [2, 3, 4, 5]
    level: 0.05
