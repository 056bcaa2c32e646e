"""The rotation group SO(3).

Coordinates of the Lie algebra so(3) are the angular velocity ``w = (w1, w2, w3)`` with
``hat(w) @ x == np.cross(w, x)``. ``Ad(R) == R`` and ``ad(w) == hat(w)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._base import Array, MatrixLieGroup

# Below this angle the closed forms switch to Taylor series (error O(theta^6) at the switch).
_SMALL = 1e-4


def _skew(w: Array) -> Array:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


class SO3(MatrixLieGroup):
    """SO(3) = {R in R^{3x3} : R^T R = I, det R = 1}.

    Defining identity of ``exp`` (Rodrigues): ``exp(w) = I + sin(t)/t W + (1 - cos t)/t^2 W^2``
    with ``t = |w|`` and ``W = hat(w)``.
    """

    dim = 3
    matrix_dim = 3
    name = "SO(3)"
    rotation_dim = 3
    kernel_code = 0

    @classmethod
    def hat(cls, xi: ArrayLike) -> Array:
        return _skew(cls.coordinates(xi))

    @classmethod
    def vee(cls, X: ArrayLike) -> Array:
        X = cls.matrix(X, "X")
        return np.array([X[2, 1], X[0, 2], X[1, 0]])

    @classmethod
    def exp(cls, xi: ArrayLike) -> Array:
        w = cls.coordinates(xi)
        t2 = float(w @ w)
        t = np.sqrt(t2)
        if t < _SMALL:
            a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
            b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        else:
            a = np.sin(t) / t
            b = (1.0 - np.cos(t)) / t2
        W = _skew(w)
        return np.eye(3) + a * W + b * (W @ W)

    @classmethod
    def log(cls, g: ArrayLike) -> Array:
        """Rotation vector ``w`` with ``|w| <= pi``; accurate near the identity and near ``pi``."""
        R = cls.matrix(g)
        cos_t = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
        skew = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
        sin_t = np.linalg.norm(skew)
        t = np.arctan2(sin_t, cos_t)
        if t < _SMALL:
            # t / sin t = 1 + t^2/6 + 7 t^4/360
            return skew * (1.0 + t * t / 6.0 + 7.0 * t**4 / 360.0)
        if t < np.pi - 1e-3:
            return skew * (t / sin_t)
        # Near pi: the antisymmetric part vanishes; read the axis off R + R^T = 2 cos t I + 2(1 - cos t) a a^T.
        S = (R + R.T) / 2.0 - cos_t * np.eye(3)
        k = int(np.argmax(np.diag(S)))
        axis = S[:, k] / np.sqrt(max(S[k, k], 1e-300))
        axis /= np.linalg.norm(axis)
        if axis @ skew < 0.0:  # the antisymmetric part fixes the sign when t < pi
            axis = -axis
        return axis * t

    @classmethod
    def Ad(cls, g: ArrayLike) -> Array:
        return cls.matrix(g).copy()

    @classmethod
    def ad(cls, xi: ArrayLike) -> Array:
        return _skew(cls.coordinates(xi))

    @classmethod
    def inverse(cls, g: ArrayLike) -> Array:
        return cls.matrix(g).T.copy()

    @classmethod
    def distance_from_group(cls, g: ArrayLike) -> float:
        """``max |R^T R - I|`` plus ``|det R - 1|``."""
        R = cls.matrix(g)
        return float(np.abs(R.T @ R - np.eye(3)).max() + abs(np.linalg.det(R) - 1.0))
