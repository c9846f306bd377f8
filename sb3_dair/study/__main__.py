"""Run, check or report a study.

python -m sb3_dair.study validate studies/cpu_repro.yaml
python -m sb3_dair.study run studies/cpu_repro.yaml [--out DIR] [--address ray://HEAD:10001] [--seeds 3 4]
    [--methods dair] [--tasks rearrange_2disc]
python -m sb3_dair.study report studies/cpu_repro.yaml [--out DIR]
python -m sb3_dair.study report studies/cpu_repro.yaml studies/cpu_repro_extra_seeds.yaml --summary results/summary

``run`` validates the file and builds every (task, method) model once before any training starts, skips finished
runs, resumes interrupted ones from their checkpoints (on a machine without them, from their committed slim
checkpoints ``resume.ckpt``: a warm resume, see :mod:`sb3_dair.study.run`), runs the rest on Ray (local unless
``--address`` or ``RAY_ADDRESS`` is given) and writes the report. Running it again after an interruption picks up
where it stopped. ``report`` of several studies writes each study's report; ``--summary DIR`` adds one table and one
learning-curve figure over all of them, a task and method of several studies pooled as seeds
(:mod:`sb3_dair.study.summary`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from sb3_dair.study.methods import check_study
from sb3_dair.study.schema import StudyError
from sb3_dair.study.validation import load_study


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sb3_dair.study", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    commands = parser.add_subparsers(dest="command", required=True)
    for name, text in (("validate", "check the study file and build every model"), ("run", "run the grid"),
                       ("report", "write tables and curves from the per-run files")):  # fmt: skip
        command = commands.add_parser(name, help=text)
        if name == "report":
            command.add_argument("study", nargs="+", help="study files (YAML)")
            command.add_argument("--summary", default=None, metavar="DIR",
                                 help="also write one summary table and figure over the studies into DIR")  # fmt: skip
        else:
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
    if args.command == "report":
        return _report(args.study, args.out, args.summary)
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
    from sb3_dair.study.grid import run_study  # the one command left: run

    try:
        results = run_study(study, args.out, args.address, args.seeds, args.methods, args.tasks)
    except StudyError as error:
        print(error, file=sys.stderr)
        return 2
    if not args.no_report:
        from sb3_dair.study.report import write_report

        write_report(study, args.out)
    return 0 if all(result["status"] == "finished" for result in results) else 1


def _report(paths: Sequence[str], out: str | None, summary: str | None) -> int:
    """Each study's report, then the summary over them if asked for."""
    from sb3_dair.study.report import write_report
    from sb3_dair.study.summary import write_summary

    if out is not None and len(paths) > 1:
        print("--out names one study's output folder: give one study with it", file=sys.stderr)
        return 2
    try:
        studies = [load_study(path) for path in paths]
        for study in studies:
            write_report(study, out)
        if summary is not None:
            write_summary(studies, [out] * len(studies), summary)
    except StudyError as error:
        print(error, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
