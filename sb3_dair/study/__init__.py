"""Reproduction studies: a committed study file (tasks x methods x seeds x budget, evaluation protocol) run on Ray,
resumable, with per-run files, tables and learning curves. ``python -m sb3_dair.study run studies/cpu_repro.yaml``."""

from sb3_dair.study.grid import run_study
from sb3_dair.study.report import write_report
from sb3_dair.study.run import execute_run
from sb3_dair.study.schema import RunSpec, Study, StudyError
from sb3_dair.study.validation import load_study, parse_study

__all__ = ["RunSpec", "Study", "StudyError", "execute_run", "load_study", "parse_study", "run_study", "write_report"]
