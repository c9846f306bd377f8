"""Small torch helpers shared by the multi-agent algorithms."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from torch import nn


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
