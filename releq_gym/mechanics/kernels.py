"""Compiled (numba) batched twin of :func:`~releq_gym.mechanics.integrator.rkmk4_step`.

Arrays are batch-major ``g: (N, 3, 3)``, ``xi: (N, 3)``, ``Fu: (N, 3)`` (the force ``F u`` in the
dual basis) and are updated in place, so that one kernel serves a batch of 8192 environments and a
single environment (``N = 1``) alike. The system enters through ``I``, ``I^{-1}`` and the group's
``kernel_code`` (:attr:`releq_gym.lie.MatrixLieGroup.kernel_code`), which selects the group's
closed forms (bracket, exp, Ad), written out per group because a generic structure-constant loop
costs about three times as much. Supported: SO(3) (code 0) and SE(2) (code 1) by
:func:`step_body` (3-vectors, 3x3 matrices, kept in registers), and SE(3) (code 2, ``xi = (omega,
v)``, 4x4 matrices) by :func:`step_body_se3`, the same RKMK4 step with the SE(3) closed forms on
6-vectors held in small scratch arrays.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from ..lie import SE2, SE3, SO3
from .system import MechanicalSystem

#: The groups whose closed forms the kernels contain, by ``group.kernel_code``.
SUPPORTED_GROUPS = {SO3.kernel_code: SO3, SE2.kernel_code: SE2, SE3.kernel_code: SE3}
#: ``kernel_code`` of SE(3), whose step is :func:`step_body_se3`.
SE3_CODE = SE3.kernel_code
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


# ---------------------------------------------------------------------------- SE(3), code 2
@nb.njit(**_JIT, inline="always")
def _se3_exp(t, E):
    """``exp(t)`` for ``t = (omega, v)`` into ``E`` (12: ``R`` row-major, then ``p = V(omega) v``)."""
    w0, w1, w2 = t[0], t[1], t[2]
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    a, b = _sinc_coefficients(t2)
    if t2 < _SERIES_T2:
        # (t - sin t) / t^3 = sum_k (-t2)^k / (2k+3)!,  k = 0..6
        c = 1.0 / 1307674368000.0
        c = c * t2 - 1.0 / 6227020800.0
        c = c * t2 + 1.0 / 39916800.0
        c = c * t2 - 1.0 / 362880.0
        c = c * t2 + 1.0 / 5040.0
        c = c * t2 - 1.0 / 120.0
        c = c * t2 + 1.0 / 6.0
    else:
        c = (1.0 - a) / t2
    E[0] = 1.0 - b * (w1 * w1 + w2 * w2)
    E[1] = -a * w2 + b * w0 * w1
    E[2] = a * w1 + b * w0 * w2
    E[3] = a * w2 + b * w0 * w1
    E[4] = 1.0 - b * (w0 * w0 + w2 * w2)
    E[5] = -a * w0 + b * w1 * w2
    E[6] = -a * w1 + b * w0 * w2
    E[7] = a * w0 + b * w1 * w2
    E[8] = 1.0 - b * (w0 * w0 + w1 * w1)
    v0, v1, v2 = t[3], t[4], t[5]
    c0, c1, c2 = w1 * v2 - w2 * v1, w2 * v0 - w0 * v2, w0 * v1 - w1 * v0  # w x v
    d0, d1, d2 = w1 * c2 - w2 * c1, w2 * c0 - w0 * c2, w0 * c1 - w1 * c0  # w x (w x v)
    E[9] = v0 + b * c0 + c * d0
    E[10] = v1 + b * c1 + c * d1
    E[11] = v2 + b * c2 + c * d2


@nb.njit(**_JIT, inline="always")
def _se3_Ad_T(E, lam, out):
    """``Ad_E^T lam = (R^T (lam_w + lam_v x p), R^T lam_v)``."""
    l0, l1, l2, m0, m1, m2 = lam[0], lam[1], lam[2], lam[3], lam[4], lam[5]
    p0, p1, p2 = E[9], E[10], E[11]
    q0 = l0 + m1 * p2 - m2 * p1
    q1 = l1 + m2 * p0 - m0 * p2
    q2 = l2 + m0 * p1 - m1 * p0
    out[0] = E[0] * q0 + E[3] * q1 + E[6] * q2
    out[1] = E[1] * q0 + E[4] * q1 + E[7] * q2
    out[2] = E[2] * q0 + E[5] * q1 + E[8] * q2
    out[3] = E[0] * m0 + E[3] * m1 + E[6] * m2
    out[4] = E[1] * m0 + E[4] * m1 + E[7] * m2
    out[5] = E[2] * m0 + E[5] * m1 + E[8] * m2


@nb.njit(**_JIT, inline="always")
def _se3_Ad_inv_T(E, f, out):
    """``Ad_{E^-1}^T f = (R f_w + p x (R f_v), R f_v)``."""
    a0 = E[0] * f[0] + E[1] * f[1] + E[2] * f[2]
    a1 = E[3] * f[0] + E[4] * f[1] + E[5] * f[2]
    a2 = E[6] * f[0] + E[7] * f[1] + E[8] * f[2]
    r0 = E[0] * f[3] + E[1] * f[4] + E[2] * f[5]
    r1 = E[3] * f[3] + E[4] * f[4] + E[5] * f[5]
    r2 = E[6] * f[3] + E[7] * f[4] + E[8] * f[5]
    p0, p1, p2 = E[9], E[10], E[11]
    out[0] = a0 + p1 * r2 - p2 * r1
    out[1] = a1 + p2 * r0 - p0 * r2
    out[2] = a2 + p0 * r1 - p1 * r0
    out[3], out[4], out[5] = r0, r1, r2


@nb.njit(**_JIT, inline="always")
def _se3_bracket(a, b, out):
    """``[a, b] = (w_a x w_b, v_a x w_b + w_a x v_b)``."""
    w0, w1, w2, v0, v1, v2 = a[0], a[1], a[2], a[3], a[4], a[5]
    x0, x1, x2, y0, y1, y2 = b[0], b[1], b[2], b[3], b[4], b[5]
    out[0] = w1 * x2 - w2 * x1
    out[1] = w2 * x0 - w0 * x2
    out[2] = w0 * x1 - w1 * x0
    out[3] = v1 * x2 - v2 * x1 + w1 * y2 - w2 * y1
    out[4] = v2 * x0 - v0 * x2 + w2 * y0 - w0 * y2
    out[5] = v0 * x1 - v1 * x0 + w0 * y1 - w1 * y0


@nb.njit(**_JIT, inline="always")
def _matvec6(M, x, out):
    for r in range(6):
        out[r] = (
            M[r, 0] * x[0] + M[r, 1] * x[1] + M[r, 2] * x[2]
            + M[r, 3] * x[3] + M[r, 4] * x[4] + M[r, 5] * x[5]
        )  # fmt: skip


@nb.njit(**_JIT, inline="always")
def _se3_stage(Iinv, theta, lam, Fu, k_out, j_out, W):
    """One RKMK stage on SE(3): ``k_out = dexp^{-1}_{-theta} xi``, ``j_out = Ad*_{exp -theta} F u``
    with ``xi = I^-1 Ad*_{exp theta} lam``; ``W`` (5, 12) is scratch."""
    E, m, x, c, d = W[0], W[1], W[2], W[3], W[4]
    _se3_exp(theta, E)
    _se3_Ad_T(E, lam, m)
    _matvec6(Iinv, m, x)
    _se3_bracket(theta, x, c)  # [theta, xi]
    _se3_bracket(theta, c, d)  # [theta, [theta, xi]]
    for r in range(6):
        k_out[r] = x[r] + 0.5 * c[r] + d[r] * _TWELFTH
    _se3_Ad_inv_T(E, Fu, j_out)


@nb.njit(**_JIT, inline="always")
def step_body_se3(I, Iinv, g, xi, Fu, h, substeps, W):
    """:func:`step_body` for SE(3): advance ``g`` (4x4) and ``xi`` (6) in place by ``substeps``
    RKMK4 steps of size ``h`` under ``Fu`` (6); ``W`` is a ``(16, 12)`` scratch array."""
    L, lam, th = W[5], W[6], W[7]
    K = W[8:12]  # k_theta of the four stages
    J = W[12:16]  # k_lam
    for _ in range(substeps):
        _matvec6(I, xi, L)
        for r in range(6):
            K[0, r] = xi[r]
            J[0, r] = Fu[r]
        hh = 0.5 * h
        for s in range(1, 4):
            a = hh if s < 3 else h
            for r in range(6):
                th[r] = a * K[s - 1, r]
                lam[r] = L[r] + a * J[s - 1, r]
            _se3_stage(Iinv, th, lam, Fu, K[s], J[s], W)
        w = h / 6.0
        for r in range(6):
            th[r] = w * (K[0, r] + 2.0 * K[1, r] + 2.0 * K[2, r] + K[3, r])
            lam[r] = L[r] + w * (J[0, r] + 2.0 * J[1, r] + 2.0 * J[2, r] + J[3, r])
        E, m = W[0], W[1]
        _se3_exp(th, E)
        _se3_Ad_T(E, lam, m)
        _matvec6(Iinv, m, xi)
        for r in range(3):
            g0, g1, g2 = g[r, 0], g[r, 1], g[r, 2]
            g[r, 3] += g0 * E[9] + g1 * E[10] + g2 * E[11]
            g[r, 0] = g0 * E[0] + g1 * E[3] + g2 * E[6]
            g[r, 1] = g0 * E[1] + g1 * E[4] + g2 * E[7]
            g[r, 2] = g0 * E[2] + g1 * E[5] + g2 * E[8]


@nb.njit(**_JIT)
def rkmk4_batch(code, I, Iinv, g, xi, Fu, dt, substeps):
    """In place: advance every ``(g[i], xi[i])`` by ``dt`` under the force ``Fu[i]`` (held)."""
    h = dt / substeps
    # the step bodies are inlined (a call per environment would cost about 100 ns)
    if code == SE3_CODE:
        W = np.empty((16, 12))
        for i in range(g.shape[0]):
            step_body_se3(I, Iinv, g[i], xi[i], Fu[i], h, substeps, W)
        return
    for i in range(g.shape[0]):
        step_body(code, I, Iinv, g[i], xi[i], Fu[i], h, substeps)


def kernel_arrays(system: MechanicalSystem) -> tuple[int, np.ndarray, np.ndarray]:
    """``(group.kernel_code, I, I^{-1})`` for :func:`rkmk4_batch` (``I^{-1}`` from the system's
    cache)."""
    code = getattr(system.group, "kernel_code", None)
    if not isinstance(code, int) or SUPPORTED_GROUPS.get(code) is not system.group:
        raise ValueError(
            f"compiled kernels support SO(3), SE(2) and SE(3), not {system.group.name}"
        )
    return (
        int(code),
        np.ascontiguousarray(system.inertia, dtype=float),
        np.ascontiguousarray(system.inertia_inv, dtype=float),
    )
