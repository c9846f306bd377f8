# Why does or doesn't the DAIR term help? Issue 12 asks for a dair_coef sweep (0.01-0.2) on one task where DAIR does
# not beat Attention. On the 2-disc task (a) both stay near 0 success within the budget (preset search step 1), where
# domination and conflict are read off policies that do not solve the task; this sweep runs the one-disc CPU task
# instead, which DAIR learns within the main job's budget (0.88-0.96 success after 120k steps, README), so that the
# term's effect on domination and conflict is measured on working policies. coef_0 is Attention on it. Everything else
# is cpu_repro's (`extends` below); two seeds (seed 1 was added after
# seed 0 had run; a run's settings hold only its own seed, so the seed-0 results stay valid).
#
#   python -m sb3_dair.study run studies/sweep_dair_coef.yaml   # 10 runs, two side by side; 27-44 min each on 2 cores
#
name: sweep_dair_coef
output_dir: results/sweep_dair_coef
seeds: [0, 1]
# Training, resources, evaluation, input scale and checkpoints: cpu_repro's, taken over unchanged.
extends: cpu_repro.yaml

methods:
  coef_0:
    algo: dair
    dair_coef: 0.0
    embed_dim: 64
  coef_0_01:
    algo: dair
    dair_coef: 0.01
    embed_dim: 64
  coef_0_05:
    algo: dair
    dair_coef: 0.05
    embed_dim: 64
  coef_0_1:
    algo: dair
    dair_coef: 0.1
    embed_dim: 64
  coef_0_2:
    algo: dair
    dair_coef: 0.2
    embed_dim: 64

tasks:
  rearrange_1disc:               # the main job's task: bimanual_gym.configs.point_rearrange_kwargs(1)
    config: point_rearrange
    n_objects: 1
    budget: 120000
