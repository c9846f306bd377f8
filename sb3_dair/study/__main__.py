"""Run, check or report a study.

python -m sb3_dair.study validate studies/cpu_repro.yaml
python -m sb3_dair.study run studies/cpu_repro.yaml [--out DIR] [--address ray://HEAD:10001]
python -m sb3_dair.study report studies/cpu_repro.yaml [--out DIR]

``run`` validates the file and builds every (task, method) model once before any training starts, skips finished
runs, resumes interrupted ones from their checkpoints, runs the rest on Ray (local unless ``--address`` or
``RAY_ADDRESS`` is given) and writes the report. Running it again after an interruption picks up where it stopped.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from sb3_dair.study.schema import Study, StudyError, load_study


def check_models(study: Study) -> None:
    """Build every (task, method) model once on its first stage's env (small buffer), so that a setting the
    algorithm refuses fails here, before any run starts."""
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_dair.study.methods import build_model

    for task in study.tasks.values():
        for method in study.methods.values():
            env_id, kwargs = task.env(task.stages_for(method)[0].n_objects)
            env = make_vec_env(env_id, n_envs=1, env_kwargs=kwargs)
            training = {**study.training_for(method), "buffer_size": 1_000}
            try:
                build_model(method, training, study.input_scale, env, seed=0)
            except Exception as error:
                raise StudyError(f"task {task.name}, method {method.name}: cannot build the model: {error}") from error
            finally:
                env.close()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sb3_dair.study", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    commands = parser.add_subparsers(dest="command", required=True)
    for name, text in (("validate", "check the study file and build every model"), ("run", "run the grid"),
                       ("report", "write tables and curves from the per-run files")):  # fmt: skip
        command = commands.add_parser(name, help=text)
        command.add_argument("study", help="study file (YAML)")
        if name != "validate":
            command.add_argument("--out", default=None, help="output folder (default: the study's output_dir)")
        if name == "run":
            command.add_argument("--address", default=None, help="Ray address (default: RAY_ADDRESS, else local)")
            command.add_argument("--no-report", action="store_true", help="do not write the report afterwards")
    args = parser.parse_args(argv)
    try:
        study = load_study(args.study)
        if args.command in ("validate", "run"):
            check_models(study)
    except StudyError as error:
        print(error, file=sys.stderr)
        return 2
    if args.command == "validate":
        runs = study.runs()
        print(f"{args.study}: valid; {len(runs)} runs ({len(study.tasks)} tasks x {len(study.methods)} methods x "
              f"{len(study.seeds)} seeds)")  # fmt: skip
        return 0
    if args.command == "run":
        from sb3_dair.study.grid import run_study

        results = run_study(study, args.out, args.address)
        if not args.no_report:
            from sb3_dair.study.report import write_report

            write_report(study, args.out)
        return 0 if all(result["status"] == "finished" for result in results) else 1
    from sb3_dair.study.report import write_report

    write_report(study, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
