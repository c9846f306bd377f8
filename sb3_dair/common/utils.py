"""Small torch helpers shared by the multi-agent algorithms."""

from __future__ import annotations

import contextlib
import numbers
from collections.abc import Iterator

import numpy as np
from torch import nn


def check_input_scale(input_scale: float) -> float:
    """``input_scale`` as a float; ``ValueError`` unless it is a finite real number > 0 (bools are refused)."""
    valid = isinstance(input_scale, numbers.Real) and not isinstance(input_scale, bool)
    if not (valid and np.isfinite(input_scale) and input_scale > 0):
        raise ValueError(f"input_scale must be a finite number > 0, got {input_scale!r}")
    return float(input_scale)


@contextlib.contextmanager
def frozen(module: nn.Module) -> Iterator[None]:
    """Disable weight gradients of ``module`` (inputs still get gradients), restoring the flags afterwards.

    Used where an actor loss differentiates through a critic: the critic's weight gradients are never needed there.
    """
    params = [p for p in module.parameters() if p.requires_grad]
    for p in params:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p in params:
            p.requires_grad_(True)
