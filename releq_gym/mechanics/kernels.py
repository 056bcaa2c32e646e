"""Compiled (numba) batched twin of :func:`~releq_gym.mechanics.integrator.rkmk4_step`.

Arrays are batch-major ``g: (N, 3, 3)``, ``xi: (N, 3)``, ``Fu: (N, 3)`` (the force ``F u`` in the
dual basis) and are updated in place, so that one kernel serves a batch of 8192 environments and a
single environment (``N = 1``) alike. The system enters through ``I``, ``I^{-1}`` and the group's
``kernel_code`` (:attr:`releq_gym.lie.MatrixLieGroup.kernel_code`), which selects the group's
closed forms (bracket, exp, Ad), written out per group because a generic structure-constant loop
costs about three times as much. Supported: SO(3) (code 0) and SE(2) (code 1).
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from ..lie import SE2, SO3
from .system import MechanicalSystem

#: The groups whose closed forms the kernels contain, by ``group.kernel_code``.
SUPPORTED_GROUPS = {SO3.kernel_code: SO3, SE2.kernel_code: SE2}
_TWELFTH = 1.0 / 12.0
_JIT: dict[str, Any] = dict(cache=True, fastmath=False, nogil=True)


# Below this squared angle the exponential's coefficients come from their Taylor polynomials in
# t^2 (7 terms, truncation error < 1e-19 relative, i.e. exact to rounding): no sqrt, sin or cos.
# Every RKMK stage of a control step at |xi| < 6 takes this branch, which makes a substep about
# twice as fast as with libm calls.
_SERIES_T2 = 0.09


@nb.njit(**_JIT, inline="always")
def _sinc_coefficients(t2):
    """``(sin t / t, (1 - cos t) / t^2)`` as functions of ``t2 = t^2``."""
    if t2 < _SERIES_T2:
        # Horner: sum_k (-t2)^k / (2k+1)!  and  sum_k (-t2)^k / (2k+2)!,  k = 0..6
        a = 1.0 / 6227020800.0
        a = a * t2 - 1.0 / 39916800.0
        a = a * t2 + 1.0 / 362880.0
        a = a * t2 - 1.0 / 5040.0
        a = a * t2 + 1.0 / 120.0
        a = a * t2 - 1.0 / 6.0
        a = a * t2 + 1.0
        b = 1.0 / 87178291200.0
        b = b * t2 - 1.0 / 479001600.0
        b = b * t2 + 1.0 / 3628800.0
        b = b * t2 - 1.0 / 40320.0
        b = b * t2 + 1.0 / 720.0
        b = b * t2 - 1.0 / 24.0
        b = b * t2 + 0.5
        return a, b
    t = math.sqrt(t2)
    return math.sin(t) / t, (1.0 - math.cos(t)) / t2


@nb.njit(**_JIT, inline="always")
def _exp_t(code, w0, w1, w2):
    """exp as a 9-tuple (row-major), closed form (Rodrigues for SO(3); SE(2) as in ``SE2.exp``);
    kept in registers."""
    if code == 0:
        a, b = _sinc_coefficients(w0 * w0 + w1 * w1 + w2 * w2)
        return (
            1.0 - b * (w1 * w1 + w2 * w2),
            -a * w2 + b * w0 * w1,
            a * w1 + b * w0 * w2,
            a * w2 + b * w0 * w1,
            1.0 - b * (w0 * w0 + w2 * w2),
            -a * w0 + b * w1 * w2,
            -a * w1 + b * w0 * w2,
            a * w0 + b * w1 * w2,
            1.0 - b * (w0 * w0 + w1 * w1),
        )
    t2 = w0 * w0
    if t2 < _SERIES_T2:
        s, b = _sinc_coefficients(t2)
        c = w0 * b
        ct, st = 1.0 - t2 * b, w0 * s
    else:
        s = math.sin(w0) / w0
        c = (1.0 - math.cos(w0)) / w0
        ct, st = math.cos(w0), math.sin(w0)
    return (ct, -st, s * w1 - c * w2, st, ct, c * w1 + s * w2, 0.0, 0.0, 1.0)


@nb.njit(**_JIT, inline="always")
def _bracket_t(code, a0, a1, a2, b0, b1, b2):
    if code == 0:
        return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    return 0.0, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@nb.njit(**_JIT, inline="always")
def _Ad_T_t(code, E, l0, l1, l2):
    """``Ad_E^T lam`` for E a 9-tuple."""
    if code == 0:
        return (
            E[0] * l0 + E[3] * l1 + E[6] * l2,
            E[1] * l0 + E[4] * l1 + E[7] * l2,
            E[2] * l0 + E[5] * l1 + E[8] * l2,
        )
    c, s, p1, p2 = E[0], E[3], E[2], E[5]
    return l0 + p2 * l1 - p1 * l2, c * l1 + s * l2, -s * l1 + c * l2


@nb.njit(**_JIT, inline="always")
def _Ad_inv_T_t(code, E, f0, f1, f2):
    """``Ad_{E^-1}^T f`` for E a 9-tuple."""
    if code == 0:
        return (
            E[0] * f0 + E[1] * f1 + E[2] * f2,
            E[3] * f0 + E[4] * f1 + E[5] * f2,
            E[6] * f0 + E[7] * f1 + E[8] * f2,
        )
    c, s, p1, p2 = E[0], E[3], E[2], E[5]
    q1 = -(c * p1 + s * p2)
    q2 = s * p1 - c * p2
    return f0 + q2 * f1 - q1 * f2, c * f1 - s * f2, s * f1 + c * f2


@nb.njit(**_JIT, inline="always")
def _stage(code, Iinv, t0, t1, t2, l0, l1, l2, f0, f1, f2):
    """One RKMK stage: ``xi = I^-1 Ad*_{exp theta} lam``; returns
    ``(dexp^{-1}_{-theta} xi, Ad*_{exp -theta} F u)``."""
    E = _exp_t(code, t0, t1, t2)
    m0, m1, m2 = _Ad_T_t(code, E, l0, l1, l2)
    x0 = Iinv[0, 0] * m0 + Iinv[0, 1] * m1 + Iinv[0, 2] * m2
    x1 = Iinv[1, 0] * m0 + Iinv[1, 1] * m1 + Iinv[1, 2] * m2
    x2 = Iinv[2, 0] * m0 + Iinv[2, 1] * m1 + Iinv[2, 2] * m2
    c0, c1, c2 = _bracket_t(code, t0, t1, t2, x0, x1, x2)  # [theta, xi]
    d0, d1, d2 = _bracket_t(code, t0, t1, t2, c0, c1, c2)  # [theta, [theta, xi]]
    k0 = x0 + 0.5 * c0 + d0 * _TWELFTH
    k1 = x1 + 0.5 * c1 + d1 * _TWELFTH
    k2 = x2 + 0.5 * c2 + d2 * _TWELFTH
    j0, j1, j2 = _Ad_inv_T_t(code, E, f0, f1, f2)
    return k0, k1, k2, j0, j1, j2


@nb.njit(**_JIT, inline="always")
def step_body(code, I, Iinv, g, xi, Fu, h, substeps):
    """Advance one ``(g, xi)`` in place by ``substeps`` momentum-preserving RKMK4 steps of size h.

    ``code`` is ``system.group.kernel_code``. Inlined by the kernels that loop over a batch
    (:func:`rkmk4_batch`, the environments' task kernel), so that no per-environment call remains
    (a call would cost about 100 ns)."""
    f0, f1, f2 = Fu[0], Fu[1], Fu[2]
    for _ in range(substeps):
        v0, v1, v2 = xi[0], xi[1], xi[2]
        L0 = I[0, 0] * v0 + I[0, 1] * v1 + I[0, 2] * v2
        L1 = I[1, 0] * v0 + I[1, 1] * v1 + I[1, 2] * v2
        L2 = I[2, 0] * v0 + I[2, 1] * v1 + I[2, 2] * v2
        # stage 1: theta = 0, so xi = xi0 and Ad* is the identity
        a0, a1, a2, A0, A1, A2 = v0, v1, v2, f0, f1, f2
        hh = 0.5 * h
        b0, b1, b2, B0, B1, B2 = _stage(
            code, Iinv, hh * a0, hh * a1, hh * a2,
            L0 + hh * A0, L1 + hh * A1, L2 + hh * A2, f0, f1, f2,
        )  # fmt: skip
        c0, c1, c2, C0, C1, C2 = _stage(
            code, Iinv, hh * b0, hh * b1, hh * b2,
            L0 + hh * B0, L1 + hh * B1, L2 + hh * B2, f0, f1, f2,
        )  # fmt: skip
        d0, d1, d2, D0, D1, D2 = _stage(
            code, Iinv, h * c0, h * c1, h * c2,
            L0 + h * C0, L1 + h * C1, L2 + h * C2, f0, f1, f2,
        )  # fmt: skip
        w = h / 6.0
        t0 = w * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
        t1 = w * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        t2 = w * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
        l0 = L0 + w * (A0 + 2.0 * B0 + 2.0 * C0 + D0)
        l1 = L1 + w * (A1 + 2.0 * B1 + 2.0 * C1 + D1)
        l2 = L2 + w * (A2 + 2.0 * B2 + 2.0 * C2 + D2)
        E = _exp_t(code, t0, t1, t2)
        m0, m1, m2 = _Ad_T_t(code, E, l0, l1, l2)
        xi[0] = Iinv[0, 0] * m0 + Iinv[0, 1] * m1 + Iinv[0, 2] * m2
        xi[1] = Iinv[1, 0] * m0 + Iinv[1, 1] * m1 + Iinv[1, 2] * m2
        xi[2] = Iinv[2, 0] * m0 + Iinv[2, 1] * m1 + Iinv[2, 2] * m2
        if code == 1:  # SE(2): rotation by angle addition, see SE2.mul_exp
            angle = math.atan2(g[1, 0], g[0, 0]) + t0
        else:
            angle = 0.0
        for r in range(3):
            g0, g1, g2 = g[r, 0], g[r, 1], g[r, 2]
            g[r, 0] = g0 * E[0] + g1 * E[3] + g2 * E[6]
            g[r, 1] = g0 * E[1] + g1 * E[4] + g2 * E[7]
            g[r, 2] = g0 * E[2] + g1 * E[5] + g2 * E[8]
        if code == 1:
            ca, sa = math.cos(angle), math.sin(angle)
            g[0, 0] = ca
            g[0, 1] = -sa
            g[1, 0] = sa
            g[1, 1] = ca


@nb.njit(**_JIT)
def rkmk4_batch(code, I, Iinv, g, xi, Fu, dt, substeps):
    """In place: advance every ``(g[i], xi[i])`` by ``dt`` under the force ``Fu[i]`` (held)."""
    h = dt / substeps
    # step_body is inlined (a call per environment would cost about 100 ns)
    for i in range(g.shape[0]):
        step_body(code, I, Iinv, g[i], xi[i], Fu[i], h, substeps)


def kernel_arrays(system: MechanicalSystem) -> tuple[int, np.ndarray, np.ndarray]:
    """``(group.kernel_code, I, I^{-1})`` for :func:`rkmk4_batch` (``I^{-1}`` from the system's
    cache)."""
    code = getattr(system.group, "kernel_code", None)
    if not isinstance(code, int) or SUPPORTED_GROUPS.get(code) is not system.group:
        raise ValueError(f"compiled kernels support SO(3) and SE(2), not {system.group.name}")
    return (
        int(code),
        np.ascontiguousarray(system.inertia, dtype=float),
        np.ascontiguousarray(system.inertia_inv, dtype=float),
    )
