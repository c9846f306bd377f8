# Issue 34's pilot, fixed before its runs: which update schedule learns more on two discs for the same compute, 0.5
# gradient updates per env sample (the grid's) or 0.125 (four times the samples)? DAIR, seed 0, each schedule to
# 150k gradient updates, the two runs side by side (one thread each).
#
#   python -m sb3_dair.study run studies/long_pilot.yaml        # local Ray, both runs side by side
#   python -m sb3_dair.study report studies/long_pilot.yaml     # tables and curves from the per-run files
#
# The task is the grid's task (a) of cpu_repro.yaml exactly: configuration point_rearrange with 2 discs
# (bimanual_gym.configs.point_rearrange_kwargs(2): BimanualPointRearrange-v0, discs and goals in a 12 cm circle,
# each point starting in a 10 cm square 12 cm from the table centre, 60-step episodes, the configuration's sparse
# reward, 5 cm success threshold), the cpu_preset() training settings (64-d encoders, lr 1e-3, batch 256, gamma
# 0.98, tau 0.05, learning_starts 1000, HER future k=4, fused Adam; 4 envs) and input_scale 10, all taken over from
# cpu_repro.yaml (`extends` below); DAIR's dair_coef 0.05 and embed_dim 64 are cpu_repro's too.
#
# The two schedules are two tasks, because a task's budget counts env samples (a task's `training` block may set
# its update schedule: buffer_size, train_freq, gradient_steps):
#   rearrange_2disc_ups0.5    4 envs x train_freq 1 -> gradient_steps 2: 0.5 updates per sample, buffer 200k (the
#                             grid's); 300k samples = 150k updates
#   rearrange_2disc_ups0.125  4 envs x train_freq 2 -> gradient_steps 1: 0.125 updates per sample, buffer 1M;
#                             1.2M samples = 150k updates
# (less 500 and 250 updates: no update during each stage's first learning_starts = 1000 samples). Each has the
# curriculum split 1:3 of the paper, a quarter of its samples on 1 disc, then 2 discs, and a learning-curve point
# (50 episodes on 2 discs, fixed env seeds) every 25k updates: every 50k and every 200k env steps. The final
# evaluation is the long grid's: 200 episodes, then transfer to 1, 3 and 4 discs.
#
# Decision rule, fixed before the pilot starts: the schedule with the higher mean success over its last three
# learning-curve points (at 100k, 125k and 150k updates: 200k/250k/300k env steps for 0.5, 800k/1M/1.2M for 0.125)
# continues to 500k updates and becomes the long grid's DAIR seed 0 (studies/long_rearrange.yaml); the other stops.
# On a tie (equal means, or both means below 0.05), 0.5 continues.
#
# The winner continues with the 1-disc stage it has had (75k or 300k samples, a quarter of the pilot's budget, not
# of the long run's): the long grid's other runs then need the same stages to be comparable with it.
name: long_pilot
output_dir: results/long_pilot
extends: cpu_repro.yaml
seeds: [0]

# Checkpoints (the replay buffer's on local disk, the slim resume.ckpt committed with the results) every 25k
# updates, ~17 minutes of training at the grid's measured ~25 updates/s (75k updates in 50 minutes): 50k env steps
# here, 200k in the 0.125 task (its own checkpoint_every). The 0.125 run's full checkpoint holds a 1M-transition
# replay buffer (~0.2 GB, written in seconds).
checkpoint_every: 50000
# The winner goes on in studies/long_rearrange.yaml from where it stopped: a finished run keeps its checkpoints.
keep_checkpoints: true

evaluation:
  episodes: 200                  # final evaluation and each transfer evaluation (the long grid's protocol)
  curve_every: 50000             # 25k updates at 0.5 updates per sample (the 0.125 task: its own curve_every)
  curve_episodes: 50             # learning-curve points

methods:
  dair:
    algo: dair                   # sb3_dair.SAC + DairPolicy
    dair_coef: 0.05              # paper
    embed_dim: 64                # cpu_preset()

tasks:
  rearrange_2disc_ups0.5:        # 0.5 updates per sample: cpu_repro's training settings unchanged
    config: point_rearrange
    n_objects: 2
    budget: 300000
    curriculum:
      - {n_objects: 1, steps: 75000}
      - {n_objects: 2, steps: 225000}
    transfer_n_objects: [1, 3, 4]
  rearrange_2disc_ups0.125:      # 0.125 updates per sample, 4x the samples
    config: point_rearrange
    n_objects: 2
    budget: 1200000
    curriculum:
      - {n_objects: 1, steps: 300000}
      - {n_objects: 2, steps: 900000}
    transfer_n_objects: [1, 3, 4]
    training:
      train_freq: 2              # one update per 2 vectorised steps of 4 envs: 8 samples
      gradient_steps: 1
      buffer_size: 1000000       # the samples of the last 125k updates (the 0.5 task's 200k: of the last 100k)
    curve_every: 200000          # 25k updates
    checkpoint_every: 200000     # 25k updates
