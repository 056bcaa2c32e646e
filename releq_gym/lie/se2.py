"""The special Euclidean group SE(2) in the paper's coordinates.

An element is ``g = [[cos th, -sin th, x], [sin th, cos th, y], [0, 0, 1]]``. Lie algebra
coordinates are ordered as in the paper, ``xi = (omega, v1, v2)``:
``hat(xi) = [[0, -omega, v1], [omega, 0, v2], [0, 0, 0]]``, so ``omega`` is the angular velocity
and ``(v1, v2)`` the body-fixed linear velocity. With this order (Example 12),
``ad(omega, v1, v2) = [[0, 0, 0], [v2, 0, -omega], [-v1, omega, 0]]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._base import Array, MatrixLieGroup

_SMALL = 1e-4


def _exp_coefficients(t: float) -> tuple[float, float]:
    """``(sin t / t, (1 - cos t) / t)`` with Taylor branches near 0."""
    if abs(t) < _SMALL:
        t2 = t * t
        return 1.0 - t2 / 6.0 + t2 * t2 / 120.0, t / 2.0 - t * t2 / 24.0 + t * t2 * t2 / 720.0
    return np.sin(t) / t, (1.0 - np.cos(t)) / t


class SE2(MatrixLieGroup):
    """SE(2), rigid motions of the plane, as 3x3 homogeneous matrices.

    Defining identity of ``exp``: ``exp(omega, v) = [[R(omega), V(omega) v], [0, 1]]`` with
    ``V(t) = [[sin t / t, -(1 - cos t)/t], [(1 - cos t)/t, sin t / t]]``.
    """

    dim = 3
    matrix_dim = 3
    name = "SE(2)"
    rotation_dim = 2
    kernel_code = 1

    @classmethod
    def hat(cls, xi: ArrayLike) -> Array:
        w, v1, v2 = cls.coordinates(xi)
        return np.array([[0.0, -w, v1], [w, 0.0, v2], [0.0, 0.0, 0.0]])

    @classmethod
    def vee(cls, X: ArrayLike) -> Array:
        X = cls.matrix(X, "X")
        return np.array([X[1, 0], X[0, 2], X[1, 2]])

    @classmethod
    def exp(cls, xi: ArrayLike) -> Array:
        w, v1, v2 = cls.coordinates(xi)
        s, c = _exp_coefficients(w)
        cw, sw = np.cos(w), np.sin(w)
        return np.array([[cw, -sw, s * v1 - c * v2], [sw, cw, c * v1 + s * v2], [0.0, 0.0, 1.0]])

    @classmethod
    def log(cls, g: ArrayLike) -> Array:
        """``(omega, v1, v2)`` with ``omega`` in ``(-pi, pi]``."""
        g = cls.matrix(g)
        w = np.arctan2(g[1, 0], g[0, 0])
        half = w / 2.0
        if abs(w) < _SMALL:
            a = 1.0 - w * w / 12.0 - w**4 / 720.0  # (t/2) cot(t/2)
        else:
            a = half * np.cos(half) / np.sin(half)
        x, y = g[0, 2], g[1, 2]
        return np.array([w, a * x + half * y, -half * x + a * y])

    @classmethod
    def Ad(cls, g: ArrayLike) -> Array:
        g = cls.matrix(g)
        return np.array(
            [[1.0, 0.0, 0.0], [g[1, 2], g[0, 0], g[0, 1]], [-g[0, 2], g[1, 0], g[1, 1]]]
        )

    @classmethod
    def ad(cls, xi: ArrayLike) -> Array:
        w, v1, v2 = cls.coordinates(xi)
        return np.array([[0.0, 0.0, 0.0], [v2, 0.0, -w], [-v1, w, 0.0]])

    @classmethod
    def inverse(cls, g: ArrayLike) -> Array:
        g = cls.matrix(g)
        R = g[:2, :2]
        out = np.eye(3)
        out[:2, :2] = R.T
        out[:2, 2] = -R.T @ g[:2, 2]
        return out

    @classmethod
    def mul_exp(cls, g: ArrayLike, xi: ArrayLike) -> Array:
        """``g @ exp(xi)`` with the rotation composed by angle addition, ``R(a) R(b) = R(a + b)``.

        At constant ``omega`` (the planar body's zero-force motion) repeated matrix products would
        repeat the same rounding of ``cos``/``sin`` every step and drift off the group as
        ``N * ulp``; angle addition keeps ``|R^T R - I|`` at rounding level for any ``N``.
        """
        g = cls.matrix(g)
        E = cls.exp(xi)
        angle = np.arctan2(g[1, 0], g[0, 0]) + float(np.asarray(xi)[0])
        out = g @ E
        c, s = np.cos(angle), np.sin(angle)
        out[:2, :2] = [[c, -s], [s, c]]
        return out

    @classmethod
    def distance_from_group(cls, g: ArrayLike) -> float:
        """``max |R^T R - I|`` of the rotation block plus the deviation of the last row."""
        g = cls.matrix(g)
        R = g[:2, :2]
        return float(
            np.abs(R.T @ R - np.eye(2)).max()
            + abs(np.linalg.det(R) - 1.0)
            + np.abs(g[2] - [0.0, 0.0, 1.0]).max()
        )
