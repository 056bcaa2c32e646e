"""Argument checks, defined once for every layer: clear errors that name the argument.

Each check returns the validated, converted value or raises ``ValueError`` (or, for a value of the
wrong kind, :class:`ArgumentTypeError`, which is both a ``TypeError`` and a ``ValueError``) whose
message starts with the argument's name, so that a user reading it knows which input to change.
Booleans are never accepted as numbers.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "ArgumentTypeError",
    "finite",
    "finite_array",
    "in_range",
    "integer",
    "nonnegative",
    "positive",
    "positive_int",
]


class ArgumentTypeError(TypeError, ValueError):
    """An argument of the wrong kind (a string for a number, ...): catchable as either base."""


def _number(name: str, value: Any) -> float:
    message = f"{name} must be finite and a number, got {value!r}"
    if isinstance(value, (bool, np.bool_)) or isinstance(value, (str, bytes)):
        raise ArgumentTypeError(message)
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ArgumentTypeError(message) from None


def finite(name: str, value: Any) -> float:
    """``float(value)``; ``ValueError`` naming ``name`` unless it is a finite number."""
    x = _number(name, value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def positive(name: str, value: Any) -> float:
    """A finite number ``> 0``."""
    x = finite(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return x


def nonnegative(name: str, value: Any) -> float:
    """A finite number ``>= 0``."""
    x = finite(name, value)
    if x < 0.0:
        raise ValueError(f"{name} must be non-negative, got {value!r}")
    return x


def in_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
    why: str = "",
) -> float:
    """A finite number in ``[low, high]`` (an end is excluded when ``*_open``); ``why`` is appended
    to the message (the reason for the bound)."""
    x = finite(name, value)
    below = x <= low if low_open else x < low
    above = x >= high if high_open else x > high
    if below or above:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        reason = f" ({why})" if why else ""
        raise ValueError(
            f"{name} must lie in {left}{low:g}, {high:g}{right}, got {value!r}{reason}"
        )
    return x


def integer(name: str, value: Any, minimum: int | None = None, maximum: int | None = None) -> int:
    """An ``int`` (not a bool, not a float) within ``[minimum, maximum]`` where given."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ArgumentTypeError(f"{name} must be an integer, got {value!r}")
    k = int(value)
    if minimum is not None and k < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    if maximum is not None and k > maximum:
        raise ValueError(f"{name} must be <= {maximum}, got {value!r}")
    return k


def positive_int(name: str, value: Any, maximum: int | None = None) -> int:
    """An integer ``>= 1`` (and ``<= maximum`` where given)."""
    return integer(name, value, 1, maximum)


def finite_array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A float copy of ``value``; ``ValueError`` naming ``name`` unless it is finite with ``shape``."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentTypeError(
            f"{name} must be a finite array of numbers of shape {shape}, got {value!r}"
        ) from None
    if array.shape != shape:
        raise ValueError(f"{name} must be a finite array of shape {shape}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a finite array (no NaN or inf), got {value!r}")
    return array
