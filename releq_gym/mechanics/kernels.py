"""Compiled (numba) batched twin of :func:`~releq_gym.mechanics.integrator.rkmk4_step`.

Arrays are batch-major ``g: (N, 3, 3)``, ``xi: (N, 3)``, ``Bu: (N, 3)`` and are updated in place,
so that one kernel serves a batch of 8192 environments and a single environment (``N = 1``) alike.
The system enters through plain arrays: the structure constants ``C`` of the algebra, ``I`` and
``I^{-1}``, and a group code (:data:`GROUP_CODES`) that selects the closed-form exponential.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..lie import SE2, SO3, MatrixLieGroup
from .system import MechanicalSystem

GROUP_CODES: dict[type[MatrixLieGroup], int] = {SO3: 0, SE2: 1}
_SMALL = 1e-4
_JIT = dict(cache=True, fastmath=False, nogil=True)


@nb.njit(**_JIT)
def _bracket(C, x, y, out):
    for k in range(3):
        s = 0.0
        for i in range(3):
            for j in range(3):
                s += C[k, i, j] * x[i] * y[j]
        out[k] = s


@nb.njit(**_JIT)
def _rhs(C, I, Iinv, xi, Bu, out, tmp, tmp2):
    # out = I^{-1} ad*_xi (I xi) + Bu ;  (ad_xi^T p)_i = sum_{k,j} C[k, j, i] xi_j p_k
    for a in range(3):
        s = 0.0
        for b in range(3):
            s += I[a, b] * xi[b]
        tmp[a] = s
    for i in range(3):
        s = 0.0
        for k in range(3):
            for j in range(3):
                s += C[k, j, i] * xi[j] * tmp[k]
        tmp2[i] = s
    for a in range(3):
        s = Bu[a]
        for b in range(3):
            s += Iinv[a, b] * tmp2[b]
        out[a] = s


@nb.njit(**_JIT)
def _dexpinv(C, u, v, out, t1, t2):
    # callers pass u = -(stage increment): see integrator.py
    _bracket(C, u, v, t1)
    _bracket(C, u, t1, t2)
    for k in range(3):
        out[k] = v[k] - 0.5 * t1[k] + t2[k] / 12.0


@nb.njit(**_JIT)
def _exp_into(code, w, E):
    if code == 0:  # SO(3), Rodrigues
        t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
        t = math.sqrt(t2)
        if t < _SMALL:
            a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
            b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        else:
            a = math.sin(t) / t
            b = (1.0 - math.cos(t)) / t2
        x, y, z = w[0], w[1], w[2]
        E[0, 0] = 1.0 - b * (y * y + z * z)
        E[0, 1] = -a * z + b * x * y
        E[0, 2] = a * y + b * x * z
        E[1, 0] = a * z + b * x * y
        E[1, 1] = 1.0 - b * (x * x + z * z)
        E[1, 2] = -a * x + b * y * z
        E[2, 0] = -a * y + b * x * z
        E[2, 1] = a * x + b * y * z
        E[2, 2] = 1.0 - b * (x * x + y * y)
    else:  # SE(2), xi = (omega, v1, v2)
        t = w[0]
        if abs(t) < _SMALL:
            t2 = t * t
            s = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
            c = t / 2.0 - t * t2 / 24.0 + t * t2 * t2 / 720.0
        else:
            s = math.sin(t) / t
            c = (1.0 - math.cos(t)) / t
        ct, st = math.cos(t), math.sin(t)
        E[0, 0] = ct
        E[0, 1] = -st
        E[0, 2] = s * w[1] - c * w[2]
        E[1, 0] = st
        E[1, 1] = ct
        E[1, 2] = c * w[1] + s * w[2]
        E[2, 0] = 0.0
        E[2, 1] = 0.0
        E[2, 2] = 1.0


@nb.njit(**_JIT)
def _step_one(code, C, I, Iinv, g, xi, Bu, h, substeps, W):
    # W: (16, 3) scratch rows; E, G2: 3x3 scratch taken from W-free locals
    F1, F2, F3, F4 = W[0], W[1], W[2], W[3]
    Y, k2, k3, k4 = W[4], W[5], W[6], W[7]
    u, t1, t2, tmp, tmp2, theta = W[8], W[9], W[10], W[11], W[12], W[13]
    E = np.empty((3, 3))
    G2 = np.empty((3, 3))
    for _ in range(substeps):
        _rhs(C, I, Iinv, xi, Bu, F1, tmp, tmp2)
        for a in range(3):
            Y[a] = xi[a] + 0.5 * h * F1[a]
            u[a] = -0.5 * h * xi[a]
        _rhs(C, I, Iinv, Y, Bu, F2, tmp, tmp2)
        _dexpinv(C, u, Y, k2, t1, t2)
        for a in range(3):
            Y[a] = xi[a] + 0.5 * h * F2[a]
            u[a] = -0.5 * h * k2[a]
        _rhs(C, I, Iinv, Y, Bu, F3, tmp, tmp2)
        _dexpinv(C, u, Y, k3, t1, t2)
        for a in range(3):
            Y[a] = xi[a] + h * F3[a]
            u[a] = -h * k3[a]
        _rhs(C, I, Iinv, Y, Bu, F4, tmp, tmp2)
        _dexpinv(C, u, Y, k4, t1, t2)
        for a in range(3):
            theta[a] = (h / 6.0) * (xi[a] + 2.0 * k2[a] + 2.0 * k3[a] + k4[a])
            xi[a] = xi[a] + (h / 6.0) * (F1[a] + 2.0 * F2[a] + 2.0 * F3[a] + F4[a])
        _exp_into(code, theta, E)
        angle = math.atan2(g[1, 0], g[0, 0]) + theta[0]  # SE(2) only, see SE2.mul_exp
        for r in range(3):
            for c in range(3):
                s = 0.0
                for k in range(3):
                    s += g[r, k] * E[k, c]
                G2[r, c] = s
        for r in range(3):
            for c in range(3):
                g[r, c] = G2[r, c]
        if code == 1:
            ca, sa = math.cos(angle), math.sin(angle)
            g[0, 0] = ca
            g[0, 1] = -sa
            g[1, 0] = sa
            g[1, 1] = ca


@nb.njit(**_JIT)
def rkmk4_batch(code, C, I, Iinv, g, xi, Bu, dt, substeps):
    """In place: advance every ``(g[i], xi[i])`` by ``dt`` under the force ``Bu[i]`` (held)."""
    h = dt / substeps
    W = np.empty((16, 3))
    for i in range(g.shape[0]):
        _step_one(code, C, I, Iinv, g[i], xi[i], Bu[i], h, substeps, W)


def kernel_arrays(system: MechanicalSystem) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """``(group code, C, I, I^{-1})`` for :func:`rkmk4_batch`."""
    if system.group not in GROUP_CODES or system.n != 3:
        raise ValueError(f"compiled kernels support SO(3) and SE(2), not {system.group.name}")
    return (
        GROUP_CODES[system.group],
        np.ascontiguousarray(system.group.structure_constants()),
        np.ascontiguousarray(system.inertia, dtype=float),
        np.ascontiguousarray(system.inertia_inv, dtype=float),
    )
