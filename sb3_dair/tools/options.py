"""The command-line options every program shares (``python -m sb3_dair``, the curriculum, the generalisation table):
one name per flag, the same checks everywhere."""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Sequence
from typing import Any

from sb3_dair.tools.args import parse_pairs


def parse_env_kwargs(pairs: Sequence[str]) -> dict[str, Any]:
    """``key=value`` strings -> kwargs, through :func:`sb3_dair.tools.args.parse_value` (Python literals such as
    ``3``, ``0.1``, ``True``, ``(1, 2)``; bare words are strings; nothing is evaluated as code)."""
    return parse_pairs(pairs, "=", "--env-kwargs")


def add_trust_args(parser: argparse.ArgumentParser) -> None:
    """``--trust-model`` and ``--allow-other-task``: the two explicit opt-ins of every program that loads models."""
    parser.add_argument(
        "--trust-model",
        action="store_true",
        help="let SB3 unpickle the model zips' objects: this runs code from the files, use it only for files you "
        "trust (by default nothing pickled is read)",
    )
    parser.add_argument(
        "--allow-other-task",
        action="store_true",
        help="run a model on another task than the one it records (same observation layout, other meaning)",
    )


def add_threads_arg(parser: argparse.ArgumentParser, default: int = 1) -> None:
    """``--num-threads`` (rl_zoo3's name) for torch's thread count; ``--threads`` is a deprecated alias."""
    parser.add_argument("--num-threads", type=int, default=default, help=f"torch threads (default {default})")
    parser.add_argument("--threads", type=int, dest="deprecated_threads", help=argparse.SUPPRESS)


def set_threads(args: argparse.Namespace) -> None:
    """Apply ``--num-threads`` (or the deprecated ``--threads``), which must be >= 1 or -1 (torch's default)."""
    threads = args.num_threads
    if args.deprecated_threads is not None:
        warnings.warn("--threads is deprecated: use --num-threads", FutureWarning, stacklevel=2)
        threads = args.deprecated_threads
    if threads == -1:
        return
    if threads < 1:
        raise ValueError(f"--num-threads must be >= 1 (or -1 for torch's default), got {threads}")
    import torch

    torch.set_num_threads(threads)
