"""The special Euclidean group SE(3), rigid motions of space, as 4x4 homogeneous matrices.

An element is ``g = [[R, p], [0, 1]]`` with ``R`` in SO(3) and ``p`` in R^3. Lie algebra
coordinates are ordered **angular first**, ``xi = (omega, v)`` with ``omega, v`` in R^3:
``hat(xi) = [[hat(omega), v], [0, 0]]``, so ``omega`` is the body angular velocity and ``v`` the
body-fixed linear velocity. This is the order of SE(2) (``(omega, v1, v2)``) and of a rigid body's
inertia written ``I = diag(J1, J2, J3, m1, m2, m3)`` (rotational block first). With it

* ``ad(omega, v) = [[hat(omega), 0], [hat(v), hat(omega)]]``;
* ``Ad(R, p) = [[R, 0], [hat(p) R, R]]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._base import Array, MatrixLieGroup
from .so3 import SO3

# Below this angle the closed forms switch to Taylor series (error O(theta^6) at the switch).
_SMALL = 1e-4


def _skew(w: Array) -> Array:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _V(w: Array) -> Array:
    """``V(w) = I + (1 - cos t)/t^2 W + (t - sin t)/t^3 W^2`` (left Jacobian of SO(3)), ``t = |w|``."""
    t2 = float(w @ w)
    if t2 < _SMALL * _SMALL:
        b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
    else:
        t = np.sqrt(t2)
        b = (1.0 - np.cos(t)) / t2
        c = (t - np.sin(t)) / (t2 * t)
    W = _skew(w)
    return np.eye(3) + b * W + c * (W @ W)


def _V_inv(w: Array) -> Array:
    """``V(w)^{-1} = I - W/2 + (1 - (t/2) cot(t/2))/t^2 W^2`` for ``t = |w| <= pi``."""
    t2 = float(w @ w)
    if t2 < _SMALL * _SMALL:
        d = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    else:
        t = np.sqrt(t2)
        half = t / 2.0
        d = (1.0 - half * np.cos(half) / np.sin(half)) / t2
    W = _skew(w)
    return np.eye(3) - 0.5 * W + d * (W @ W)


class SE3(MatrixLieGroup):
    """SE(3) = {[[R, p], [0, 1]] : R in SO(3), p in R^3}, coordinates ``xi = (omega, v)``.

    Defining identity of ``exp``: ``exp(omega, v) = [[exp_SO3(omega), V(omega) v], [0, 1]]`` with
    ``V(w) = I + (1 - cos t)/t^2 hat(w) + (t - sin t)/t^3 hat(w)^2``, ``t = |w|``; ``log`` inverts
    it with ``|omega| <= pi`` (the rotation part by :meth:`SO3.log`, accurate near ``pi``, and
    ``v = V(omega)^{-1} p``, which is finite up to ``|omega| = pi``).
    """

    dim = 6
    matrix_dim = 4
    name = "SE(3)"
    rotation_dim = 3
    kernel_code = 2

    @classmethod
    def hat(cls, xi: ArrayLike) -> Array:
        xi = cls.coordinates(xi)
        X = np.zeros((4, 4))
        X[:3, :3] = _skew(xi[:3])
        X[:3, 3] = xi[3:]
        return X

    @classmethod
    def vee(cls, X: ArrayLike) -> Array:
        X = cls.matrix(X, "X")
        return np.array([X[2, 1], X[0, 2], X[1, 0], X[0, 3], X[1, 3], X[2, 3]])

    @classmethod
    def exp(cls, xi: ArrayLike) -> Array:
        xi = cls.coordinates(xi)
        w, v = xi[:3], xi[3:]
        g = np.eye(4)
        g[:3, :3] = SO3.exp(w)
        g[:3, 3] = _V(w) @ v
        return g

    @classmethod
    def log(cls, g: ArrayLike) -> Array:
        """``(omega, v)`` with ``|omega| <= pi``; accurate near the identity and near ``pi``."""
        g = cls.matrix(g)
        w = SO3.log(g[:3, :3])
        return np.concatenate([w, _V_inv(w) @ g[:3, 3]])

    @classmethod
    def Ad(cls, g: ArrayLike) -> Array:
        g = cls.matrix(g)
        R = g[:3, :3]
        out = np.zeros((6, 6))
        out[:3, :3] = R
        out[3:, 3:] = R
        out[3:, :3] = _skew(g[:3, 3]) @ R
        return out

    @classmethod
    def ad(cls, xi: ArrayLike) -> Array:
        xi = cls.coordinates(xi)
        W = _skew(xi[:3])
        out = np.zeros((6, 6))
        out[:3, :3] = W
        out[3:, 3:] = W
        out[3:, :3] = _skew(xi[3:])
        return out

    @classmethod
    def inverse(cls, g: ArrayLike) -> Array:
        g = cls.matrix(g)
        R = g[:3, :3]
        out = np.eye(4)
        out[:3, :3] = R.T
        out[:3, 3] = -R.T @ g[:3, 3]
        return out

    @classmethod
    def distance_from_group(cls, g: ArrayLike) -> float:
        """``max |R^T R - I|`` of the rotation block, ``|det R - 1|`` and the last row's deviation."""
        g = cls.matrix(g)
        R = g[:3, :3]
        return float(
            np.abs(R.T @ R - np.eye(3)).max()
            + abs(np.linalg.det(R) - 1.0)
            + np.abs(g[3] - [0.0, 0.0, 0.0, 1.0]).max()
        )
