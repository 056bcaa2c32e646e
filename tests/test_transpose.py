"""``releq_gym._transpose``: the 8x8 transposes move every value unchanged to its place and touch
nothing else."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from releq_gym._numba import nb
from releq_gym._transpose import transpose8

MASKS = [0xFF, 0x0F, 0x3F, 0xFC, 0x01, 0x80]
KERNELS = {
    (rows, keep, f32): transpose8(rows=rows, keep=keep, float32=f32)
    for rows in MASKS
    for keep in MASKS
    for f32 in (False, True)
    if rows == 0xFF or keep == 0xFF
}


def _caller(kernel):  # one compiled caller per intrinsic
    @nb.njit
    def call(src, s_off, s_stride, dst, d_off, d_stride):
        kernel(src, s_off, s_stride, dst, d_off, d_stride)

    return call


CALLERS = {key: _caller(kernel) for key, kernel in KERNELS.items()}


@settings(max_examples=60, deadline=None)
@given(
    key=st.sampled_from(sorted(KERNELS)),
    s_off=st.integers(0, 20),
    s_stride=st.integers(8, 30),
    d_off=st.integers(0, 20),
    d_stride=st.integers(8, 30),
    seed=st.integers(0, 2**32 - 1),
)
def test_transpose8_moves_each_value_to_its_place_and_nothing_else(
    key, s_off, s_stride, d_off, d_stride, seed
):
    rows, keep, f32 = key
    rng = np.random.default_rng(seed)
    src = rng.normal(size=s_off + 7 * s_stride + 8)
    dtype = np.float32 if f32 else np.float64
    dst = rng.normal(size=d_off + 7 * d_stride + 8 + 5).astype(dtype)
    expected = dst.copy()
    a = np.array([src[s_off + r * s_stride : s_off + r * s_stride + 8] for r in range(8)])
    for k in range(8):
        if rows >> k & 1:
            row = expected[d_off + k * d_stride : d_off + k * d_stride + 8]
            for e in range(8):
                if keep >> e & 1:
                    row[e] = a[e, k]
    CALLERS[key](src, s_off, s_stride, dst, d_off, d_stride)
    np.testing.assert_array_equal(dst, expected)


def test_transpose8_works_on_two_dimensional_arrays_by_flat_offsets():
    state = np.arange(10 * 13, dtype=float).reshape(10, 13)
    W = np.full(8 * 16, -1.0)
    CALLERS[(0xFF, 0xFF, False)](state, 2 * 13 + 3, 13, W, 4, 16)
    for k in range(8):
        np.testing.assert_array_equal(W[4 + 16 * k : 12 + 16 * k], state[2:10, 3 + k])


def test_transpose8_rejects_bad_masks():
    with pytest.raises(ValueError, match="rows and keep"):
        transpose8(rows=0)
    with pytest.raises(ValueError, match="rows and keep"):
        transpose8(keep=0x100)
