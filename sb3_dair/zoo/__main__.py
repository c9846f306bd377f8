"""``python -m sb3_dair.zoo {train,enjoy,record_video,check} ...``: rl_zoo3's commands with the DAIR algorithms.

``train``, ``enjoy`` and ``record_video`` take rl_zoo3's arguments (``--algo dair|attention|maddpg|sac|...``), whose
``key:value`` values (``--env-kwargs``, ``-params``) are parsed without ``eval`` (:mod:`sb3_dair.tools.args`);
``train --trust-model`` lets SB3 unpickle the ``--trained-agent`` zip and its replay buffer (by default no pickle of
it is read). ``check FILE...`` validates zoo config files (see :func:`sb3_dair.zoo.check_config`).
"""

from __future__ import annotations

import runpy
import sys

COMMANDS = ("train", "enjoy", "record_video", "check")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in COMMANDS:
        print(f"usage: python -m sb3_dair.zoo {{{','.join(COMMANDS)}}} [rl_zoo3 arguments...]", file=sys.stderr)
        return 2
    command, rest = argv[0], argv[1:]
    if command == "check":
        from sb3_dair.zoo.config import check_config

        problems = [f"{path}: {problem}" for path in rest for problem in check_config(path)]
        print("\n".join(problems) if problems else f"{len(rest)} config file(s) OK")
        return 1 if problems else 0

    from sb3_dair.zoo.registration import register_algos

    register_algos()
    if "--trust-model" in rest:
        if command != "train":
            print(
                f"error: --trust-model applies to train (--trained-agent); {command} is rl_zoo3's own", file=sys.stderr
            )
            return 2
        from sb3_dair.zoo.experiment import ZooExperimentManager

        rest = [arg for arg in rest if arg != "--trust-model"]
        ZooExperimentManager.trust_model = True
    sys.argv = [f"sb3_dair.zoo {command}", *rest]
    if command == "train":
        import rl_zoo3.train

        rl_zoo3.train.train()
    elif command == "enjoy":
        import rl_zoo3.enjoy

        rl_zoo3.enjoy.enjoy()
    else:  # record_video has no function: its code is under ``if __name__ == "__main__"``
        runpy.run_module("rl_zoo3.record_video", run_name="__main__")
    return 0


if __name__ == "__main__":
    sys.exit(main())
