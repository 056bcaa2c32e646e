"""The kernels' atan2 (releq_gym.mechanics.kernels.atan2) against libm's."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from releq_gym.mechanics.kernels import FAST, atan2

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@nb.njit(fastmath=FAST)
def _atan2_all(y, x, out):
    # the kernels inline atan2 into fastmath code: test it compiled the same way
    for i in range(y.size):
        out[i] = atan2(y[i], x[i])


def _ulps(a: float, b: float) -> float:
    return abs(a - b) / math.ulp(max(abs(b), 1e-300))


@settings(max_examples=500, deadline=None)
@given(finite, finite)
def test_within_three_ulp_of_libm(y, x):
    out = np.empty(1)
    _atan2_all(np.array([y]), np.array([x]), out)
    expected = math.atan2(y, x)
    assert _ulps(out[0], expected) <= 3.0 or abs(out[0] - expected) < 1e-300, (y, x)


def test_dense_grid_and_the_pose_error_range():
    rng = np.random.default_rng(0)
    y = np.concatenate([rng.normal(size=20000), 1e-3 * rng.normal(size=20000)])
    x = np.concatenate([rng.normal(size=20000), 1.0 + 1e-3 * rng.normal(size=20000)])
    out = np.empty_like(y)
    _atan2_all(y, x, out)
    expected = np.arctan2(y, x)
    ulps = np.abs(out - expected) / np.spacing(np.abs(expected))
    assert ulps.max() <= 3.0
    assert np.mean(ulps > 2.0) < 1e-4  # 3 ulp is rare
    assert np.mean(out == expected) > 0.5  # mostly correctly rounded


@pytest.mark.parametrize(
    ("y", "x"),
    [(0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0), (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0),
     (-1.0, 0.0), (1.0, 1.0), (-1.0, -1.0), (1e-310, 1.0), (1.0, 1e-310), (5e-324, -1.0)],
)  # fmt: skip
def test_signed_zeros_quadrants_and_subnormals(y, x):
    out = np.empty(1)
    _atan2_all(np.array([y]), np.array([x]), out)
    expected = math.atan2(y, x)
    assert out[0] == pytest.approx(expected, rel=4.5e-16, abs=0.0)
    assert math.copysign(1.0, out[0]) == math.copysign(1.0, expected)


def test_nan_in_nan_out():
    out = np.empty(2)
    _atan2_all(np.array([math.nan, 1.0]), np.array([1.0, math.nan]), out)
    assert np.isnan(out).all()
