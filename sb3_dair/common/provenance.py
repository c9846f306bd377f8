"""What a result depends on besides the code and its settings: library versions and the CPU's instruction set.

Fixed-seed training is bit-identical only on the same combination (docs/usage.md, "Reproducibility"): torch picks its
kernels by the CPU's capability (AVX2, AVX-512), so the same study run gave another learning curve on an AVX2 EPYC
than on the AVX-512 Xeon it first ran on, while the saved model evaluated identically on both. The study's
``result.json``, the main job's ``metrics.json`` and every benchmark report record it next to their results (the
torch thread count, a setting, is recorded with the other settings); files written before this module existed do
not.
"""

from __future__ import annotations

import platform
from importlib import metadata
from pathlib import Path

import torch as th
from stable_baselines3.common.utils import get_system_info

PACKAGES = ("mujoco", "gymnasium-robotics", "rl_zoo3")


def cpu_model() -> str:
    """The CPU's model name from ``/proc/cpuinfo`` (Linux), else what :mod:`platform` knows."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:  # not Linux, or not readable: a record must never fail the run that writes it
        lines = []
    for line in lines:
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def _version(package: str) -> str | None:
    """The installed version of ``package``, ``None`` where it is not installed."""
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def system_info() -> dict[str, str | None]:
    """SB3's ``get_system_info()`` plus the MuJoCo, gymnasium-robotics and rl_zoo3 versions, the CPU and, on a CUDA
    machine, the GPU and the CUDA and cuDNN versions.

    :return: a JSON-ready mapping, e.g. ``{"PyTorch": "2.13.0+cpu", "mujoco": "3.3.7", "cpu_capability": "AVX2", ...}``
    """
    info: dict[str, str | None] = dict(get_system_info(print_info=False)[0])
    info.update({package: _version(package) for package in PACKAGES})
    info.update(cpu=cpu_model(), cpu_capability=th.backends.cpu.get_cpu_capability())
    if th.cuda.is_available():  # CUDA kernels differ by GPU and library version too
        info.update(gpu=th.cuda.get_device_name(), cuda=th.version.cuda, cudnn=str(th.backends.cudnn.version()))
    return info
