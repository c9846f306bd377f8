"""Run, check or report a study.

python -m sb3_dair.study validate studies/cpu_repro.yaml
python -m sb3_dair.study run studies/cpu_repro.yaml [--out DIR] [--address ray://HEAD:10001] [--seeds 3 4]
    [--methods dair] [--tasks rearrange_2disc]
python -m sb3_dair.study report studies/cpu_repro.yaml [--out DIR]

``run`` validates the file and builds every (task, method) model once before any training starts, skips finished
runs, resumes interrupted ones from their checkpoints (on a machine without them, from their committed slim
checkpoints ``resume.ckpt``: a warm resume, see :mod:`sb3_dair.study.run`), runs the rest on Ray (local unless
``--address`` or ``RAY_ADDRESS`` is given) and writes the report. Running it again after an interruption picks up
where it stopped.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from sb3_dair.study.methods import check_study
from sb3_dair.study.schema import StudyError, load_study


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
            command.add_argument("--seeds", type=int, nargs="+", default=None,
                                 help="run only these of the study's seeds (default: all)")  # fmt: skip
            command.add_argument("--methods", nargs="+", default=None,
                                 help="run only these of the study's methods (default: all)")  # fmt: skip
            command.add_argument("--tasks", nargs="+", default=None,
                                 help="run only these of the study's tasks (default: all)")  # fmt: skip
    args = parser.parse_args(argv)
    try:
        study = load_study(args.study)
        if args.command == "validate":  # run_study checks it too, before any run starts
            check_study(study)
    except StudyError as error:
        print(error, file=sys.stderr)
        return 2
    if args.command == "validate":
        runs = study.runs()
        tests = f"; {len(study.planned_tests)} planned test(s)" if study.planned_tests else ""
        print(f"{args.study}: valid; {len(runs)} runs ({len(study.tasks)} tasks x {len(study.methods)} methods x "
              f"{len(study.seeds)} seeds){tests}")  # fmt: skip
        return 0
    if args.command == "run":
        from sb3_dair.study.grid import run_study

        try:
            results = run_study(study, args.out, args.address, args.seeds, args.methods, args.tasks)
        except StudyError as error:
            print(error, file=sys.stderr)
            return 2
        if not args.no_report:
            from sb3_dair.study.report import write_report

            write_report(study, args.out)
        return 0 if all(result["status"] == "finished" for result in results) else 1
    from sb3_dair.study.report import write_report

    write_report(study, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
