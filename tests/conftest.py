"""Shared test settings."""

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

settings.register_profile(
    "ci", max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("ci")


def _info_reference(state_row: np.ndarray, col: int, shape: tuple, kind: str, dt: float):
    """What the info builders must give for one ``INFO_FIELDS`` entry of one state row."""
    if kind == "array":
        return state_row[col : col + math.prod(shape)].reshape(shape)
    if kind == "bool":
        return state_row[col] != 0.0
    if kind == "time":
        return state_row[col] * dt
    return state_row[col]


@pytest.fixture
def info_reference():
    """The reference value of an info field read from a state row (shared by the env tests)."""
    return _info_reference
