"""``releq_gym._fma``: one rounding, the same in compiled scalar and vector code and in Python."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from releq_gym._fma import fma, fma_python
from releq_gym._numba import nb


@nb.njit(error_model="numpy")
def _scalar(a, b, c):
    return fma(a, b, c)


@nb.njit(error_model="numpy")
def _vector(a, b, c, out):
    for i in range(a.shape[0]):  # vectorized: packed vfmadd...pd plus a scalar remainder
        out[i] = fma(a[i], b[i], c[i])


def _exact(a: float, b: float, c: float) -> float:
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    return float(exact) if exact != 0 else a * b + c


_FINITE = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e150, max_value=1e150)


@settings(max_examples=300, deadline=None)
@given(_FINITE, _FINITE, _FINITE)
def test_one_rounding_of_the_exact_value(a, b, c):
    expected = _exact(a, b, c)
    assert fma_python(a, b, c) == expected
    assert _scalar(a, b, c) == expected


def test_differs_from_a_multiply_then_an_add():
    """``(1 + u)(1 - u) - 1 = -u^2`` exactly; rounding the product first gives 0."""
    u = 2.0**-52
    a, b = 1.0 + u, 1.0 - u
    assert a * b - 1.0 == 0.0
    assert _scalar(a, b, -1.0) == -(u * u)
    assert fma_python(a, b, -1.0) == -(u * u)


def test_vector_lanes_equal_the_scalar_call():
    """Every lane of a vectorized loop (body and remainder) equals the scalar fma, bit for bit."""
    rng = np.random.default_rng(0)
    n = 67  # eight-lane body plus a remainder
    a, b = 1.0 + rng.normal(size=n) * 1e-8, 1.0 - rng.normal(size=n) * 1e-8
    c = -np.ones(n)
    out = np.empty(n)
    _vector(a, b, c, out)
    scalar = np.array([_scalar(x, y, z) for x, y, z in zip(a, b, c)])
    assert out.tobytes() == scalar.tobytes()
    assert np.array_equal(out, [_exact(float(x), float(y), -1.0) for x, y in zip(a, b)])
    assert not np.array_equal(out, a * b + c)  # the single rounding shows


def test_special_values():
    inf, nan = math.inf, math.nan
    assert math.isnan(_scalar(inf, 0.0, 1.0)) and math.isnan(fma_python(inf, 0.0, 1.0))
    assert _scalar(inf, 2.0, 1.0) == inf == fma_python(inf, 2.0, 1.0)
    assert math.isnan(_scalar(nan, 1.0, 1.0)) and math.isnan(fma_python(nan, 1.0, 1.0))
    assert math.copysign(1.0, _scalar(-0.0, 1.0, -0.0)) == -1.0
    assert math.copysign(1.0, fma_python(-0.0, 1.0, -0.0)) == -1.0
    assert (
        math.copysign(1.0, fma_python(2.0, 3.0, -6.0))
        == 1.0
        == math.copysign(1.0, _scalar(2.0, 3.0, -6.0))
    )
    assert fma_python(1e308, 10.0, 0.0) == inf == _scalar(1e308, 10.0, 0.0)


def test_python_twin_on_other_operands_is_multiply_add():
    """What the flop count relies on: operands that are not floats get ``a * b + c``."""

    class Counted:
        ops = 0

        def __init__(self, v):
            self.v = v

        def __mul__(self, o):
            Counted.ops += 1
            return Counted(self.v * o)

        def __add__(self, o):
            Counted.ops += 1
            return Counted(self.v + o)

    assert fma_python(Counted(2.0), 3.0, 1.0).v == 7.0
    assert Counted.ops == 2
