"""Argument checks shared by the control primitives (clear errors, never silent wrong answers)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def finite_scalar(name: str, value: Any) -> float:
    """``float(value)``, or ``ValueError`` naming ``name`` if it is not a finite number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def finite_array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A float copy of ``value``, or ``ValueError`` unless it is finite with this ``shape``."""
    array = np.array(value, dtype=float)
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a finite array of shape {shape}, got {value!r}")
    return array
