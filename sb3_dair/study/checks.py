"""The value checks of a study file's schema: each takes a parsed YAML value and returns it normalised, or raises
``ValueError`` with the reason (``must be an int >= 1, got -5``); :mod:`sb3_dair.study.validation` adds the value's
path in the file."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


def integer(minimum: int = 0) -> Callable[[Any], int]:
    """An int (not a bool) >= ``minimum``."""

    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise ValueError(f"must be an int >= {minimum}, got {value!r}")
        return value

    return check


def number(minimum: float, maximum: float = math.inf, open_min: bool = False) -> Callable[[Any], float]:
    """A finite int or float in [``minimum``, ``maximum``] (``open_min``: above ``minimum``), as a float."""

    def check(value: Any) -> float:
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        ok = ok and (value > minimum if open_min else value >= minimum) and value <= maximum
        if not ok:
            low = f"> {minimum}" if open_min else f">= {minimum}"
            high = "" if maximum == math.inf else f" and <= {maximum}"
            raise ValueError(f"must be a number {low}{high}, got {value!r}")
        return float(value)

    return check


def boolean(value: Any) -> bool:
    """``true`` or ``false``."""
    if not isinstance(value, bool):
        raise ValueError(f"must be true or false, got {value!r}")
    return value


def boolean_or_auto(value: Any) -> bool | str:
    """``true``, ``false`` or ``"auto"``."""
    if not (isinstance(value, bool) or value == "auto"):
        raise ValueError(f"must be true, false or auto, got {value!r}")
    return value


def choice(*choices: str) -> Callable[[Any], str]:
    """One of ``choices``."""

    def check(value: Any) -> str:
        if value not in choices:
            raise ValueError(f"must be one of {list(choices)}, got {value!r}")
        return value

    return check


def integer_list(minimum: int, allow_empty: bool = False) -> Callable[[Any], list[int]]:
    """A list of ints >= ``minimum``, non-empty unless ``allow_empty``."""
    item = integer(minimum)

    def check(value: Any) -> list[int]:
        if not isinstance(value, list) or (not value and not allow_empty):
            raise ValueError(f"must be a {'' if allow_empty else 'non-empty '}list of ints >= {minimum}, got {value!r}")
        try:
            return [item(v) for v in value]
        except ValueError:
            raise ValueError(f"must be a list of ints >= {minimum}, got {value!r}") from None

    return check


def name_of(value: Any) -> str:
    """A name for a study, method, task or test: it becomes a folder name, so no path separators."""
    if not isinstance(value, str) or not _NAME.match(value):
        raise ValueError(f"must be a name of letters, digits, '_', '.', '-' (at most 64), got {value!r}")
    return value
