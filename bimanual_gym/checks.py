"""Argument checks shared by the scenes, tasks and env: a clear error naming the parameter and its allowed values."""

from __future__ import annotations

import numbers

import numpy as np


def check_count(name: str, value: object, minimum: int = 1, maximum: int | None = None) -> int:
    """``value`` as an ``int`` in ``[minimum, maximum]``; ``TypeError`` for non-integers (``True`` and ``2.0`` too)."""
    bounds = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer {bounds}, got {value!r} ({type(value).__name__})")
    if value < minimum or (maximum is not None and value > maximum):
        raise ValueError(f"{name} must be an integer {bounds}, got {value!r}")
    return int(value)


def check_real(
    name: str,
    value: object,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """``value`` as a finite ``float`` within the given bounds (``low_open``: ``> low`` instead of ``>= low``).

    ``TypeError`` for anything that is not a real number (strings such as ``"0.1"`` and bools included), ``ValueError``
    for NaN, infinities and values out of range.
    """
    bounds = _bounds_text(low, high, low_open, high_open, unit)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a finite number{bounds}, got {value!r} ({type(value).__name__})")
    number = float(value)
    too_low = low is not None and (number <= low if low_open else number < low)
    too_high = high is not None and (number >= high if high_open else number > high)
    if not np.isfinite(number) or too_low or too_high:
        raise ValueError(f"{name} must be a finite number{bounds}, got {value!r}")
    return number


def _bounds_text(low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str) -> str:
    unit = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f" in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{unit}"
    if low is not None:
        return f" {'>' if low_open else '>='} {low:g}{unit}"
    if high is not None:
        return f" {'<' if high_open else '<='} {high:g}{unit}"
    return ""
