"""Learning curves of several methods and seeds (paper Figures 4-5), from SB3 progress.csv or TensorBoard logs.

Log each run with the criteria callbacks, one directory per method and seed (runs/<method>/seed<k>):

    model.set_logger(configure("runs/dair/seed0", ["csv"]))  # or ["tensorboard"], or SAC(..., tensorboard_log=...)
    model.learn(n, callback=[BimanualMetricsCallback(), BimanualEvalCallback(eval_env, eval_freq=5000)])

python examples/learning_curves.py runs/dair/seed0 runs/dair/seed1 runs/sac/seed0 runs/sac/seed1
Same as: python -m sb3_dair curves runs/*/seed* --metrics success_rate domination_rate conflict_rate --output c.png
"""

import sys

from sb3_dair.plots import load_run, parse_run_specs, plot_learning_curves

metrics = ("success_rate", "domination_rate", "conflict_rate", "finish_steps")
runs = {
    method: [load_run(path, metrics) for path in paths]  # eval/ columns when logged, else rollout/
    for method, paths in parse_run_specs(sys.argv[1:]).items()  # METHOD=PATH, or the run directory's parent name
}
plot_learning_curves(runs, "learning_curves.png", metrics)
print("wrote learning_curves.png")
