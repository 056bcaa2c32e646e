"""Compiled (numba) twin of :func:`~releq_gym.mechanics.integrator.rkmk4_step` over blocks of systems.

**Layout.** The integrator works on *blocks* of up to :data:`BLOCK` systems held as a structure of
arrays: one flat float64 scratch array ``W`` in which every scalar component (an entry of ``g``,
of ``xi``, of the force, of a stage's exponential, ...) is a row of ``BLOCK`` consecutive lanes,
``W[row * BLOCK + j]`` for lane ``j``. Every loop of the integrator runs over the lanes of a block
with the same straight-line arithmetic in each lane, at constant distances between rows, so the
compiler turns it into packed SIMD code (``vfmadd...pd``; ``tests/test_kernel_vectorized.py``
checks the machine code), and a block's whole state stays in the L1 cache through all substeps
and stages. Row offsets: :data:`ROWS_3` (SO(3), SE(2): 3-vectors, 3x3 matrices) and
:data:`ROWS_SE3` (SE(3): 6-vectors, ``g``'s top three rows ``(R | p)`` row-major).

**Exponentials.** In the vector lanes every stage's exponential takes its Taylor series in
``t^2`` (``t`` the rotation angle; 10 terms, truncation error below 3e-20 relative for
``t^2 < 1``, i.e. exact to rounding; no sqrt, sin or cos); a scalar pass afterwards recomputes
the closed form in the lanes with ``t^2 >= 1`` (none in an environment, whose substep angle is at
most 1). The pass is entered only when a lane needs it: LLVM if-converts its loop and would
otherwise call ``sin`` and ``cos`` in every lane of every stage (a libm call per lane in the hot
loop; ``experiments.perf``'s breakdown shows what removing it gave).

**Fused multiply-adds.** The integrators' multiply-adds (Horner steps, dot products, cross
products, the RK sums) are written as explicit ``fma(a, b, c)`` calls (:mod:`releq_gym._fma`, LLVM's
``llvm.fma.f64``: ``a * b + c`` rounded once), vectorized to ``vfmadd...pd``: one instruction
where a separate multiply and add take two, and the same numbers in the vector loop,
its scalar remainder and on every machine (a fast-math licence to contract would not be).

**Vector width.** On processors with AVX-512 the package has LLVM prefer 512-bit vectors
(:mod:`releq_gym._numba`; the same numbers at either width).

**Groups.** The system enters through ``I``, ``I^{-1}`` and the group's ``kernel_code``
(:attr:`releq_gym.lie.MatrixLieGroup.kernel_code`), which selects the group's closed forms
(bracket, exp, ``Ad^T``), written out per group: SO(3) (code 0) and SE(2) (code 1) by
:func:`integrate_block`, SE(3) (code 2, ``xi = (omega, v)``) by :func:`integrate_block_se3`. On
SE(2) the rotation block of ``g`` is renormalised after each substep (first-order, exact to
rounding), so that it stays orthogonal to rounding over any number of steps.

:func:`rkmk4_batch` applies them to batch-major arrays ``g: (N, k, k)``, ``xi: (N, n)``; the
environments' task kernels (:mod:`releq_gym.envs.task_kernels`) call the block integrators
directly, fused with the task's own work on the same block.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._fma import fma
from .._numba import nb
from ..lie import SE2, SE3, SO3
from .system import MechanicalSystem

#: The groups whose closed forms the kernels contain, by ``group.kernel_code``.
SUPPORTED_GROUPS = {SO3.kernel_code: SO3, SE2.kernel_code: SE2, SE3.kernel_code: SE3}
#: ``kernel_code`` of SE(3), whose block integrator is :func:`integrate_block_se3`.
SE3_CODE = SE3.kernel_code
#: Lanes per block: 32 float64 per row. A task step touches 45 rows of its block (11 KiB) for n = 3
#: and 78 (20 KiB) for SE(3); with the block's 32 persistent state rows it reads (10 KiB and 17 KiB)
#: that is inside a 48 KiB L1 data cache (at 64 lanes SE(3)'s would be 39 KiB + 34 KiB).
BLOCK = 32
_B = BLOCK
# No fast-math licence: with any (even only contracting a multiply and an add into a fused
# multiply-add, which LLVM is allowed but not obliged to do) the vector loop and its scalar
# remainder may be rounded differently (measured: the planar body's batched and single numbers
# then differ), and a system's numbers would depend on its lane in the block, i.e. on the batch
# size. The integrators' multiply-adds are instead explicit ``fma`` calls (releq_gym._fma: one
# rounding, the same in every lane and on every machine), every other operation plain IEEE, so
# single and batched environments agree bit for bit (tested).
FAST: bool = False
_JIT: dict[str, Any] = dict(cache=True, fastmath=FAST, nogil=True, error_model="numpy")
# the series branch of the exponentials: t^2 below this (10 Taylor terms exact to rounding); an
# environment's substep angle is at most 1 (releq_gym.envs.config.MAX_SUBSTEP_ANGLE)
_SERIES_T2 = 1.0


#: Row offsets of a block for n = 3 (SO(3), SE(2)): inputs ``G`` (9: ``g`` row-major), ``X``
#: (3: ``xi``), ``F`` (3: the force ``F u`` in the dual basis); scratch ``E`` (9: a stage's
#: exponential), ``TH`` (theta), ``LA`` (lambda), ``L`` (momentum at the substep's start),
#: ``KS``/``JS`` (the RK sums of the stages' slopes), ``T2`` (theta's squared angle); ``WIDTH``
#: rows in all.
ROWS_3 = dict(G=0, X=9, F=12, E=15, TH=24, LA=27, L=30, KS=33, JS=36, T2=39, WIDTH=40)
#: With per-lane systems (``lanes=True``), each lane's ``I`` and ``I^{-1}`` (row-major) are read
#: from the rows ``I`` and ``IINV`` after the scratch (``LANES_WIDTH`` rows in all).
ROWS_3.update(I=40, IINV=49, LANES_WIDTH=58)
#: Row offsets of a block for SE(3): ``G`` (12: the top three rows of ``g``, ``(R | p)``, row-major:
#: ``R_00 R_01 R_02 p_0 R_10 ...``, the order of the state row's columns), ``X`` (6), ``F``
#: (6), then the scratch rows of :data:`ROWS_3` at widths 12 (``E``: ``R`` and ``V(omega) v``)
#: and 6.
ROWS_SE3 = dict(G=0, X=12, F=18, E=24, TH=36, LA=42, L=48, KS=54, JS=60, T2=66, WIDTH=67)
ROWS_SE3.update(I=67, IINV=103, LANES_WIDTH=139)
# compile-time constants (numba freezes module globals)
_R3_G, _R3_X, _R3_F, _R3_E, _R3_TH = (ROWS_3[k] for k in ("G", "X", "F", "E", "TH"))
_R3_LA, _R3_L, _R3_KS, _R3_JS, _R3_T2 = (ROWS_3[k] for k in ("LA", "L", "KS", "JS", "T2"))
_R3_WIDTH = ROWS_3["WIDTH"]
_R3_I, _R3_IINV = ROWS_3["I"], ROWS_3["IINV"]
_R6_G, _R6_X, _R6_F, _R6_E, _R6_TH = (ROWS_SE3[k] for k in ("G", "X", "F", "E", "TH"))
_R6_LA, _R6_L, _R6_KS, _R6_JS, _R6_T2 = (ROWS_SE3[k] for k in ("LA", "L", "KS", "JS", "T2"))
_R6_WIDTH = ROWS_SE3["WIDTH"]
_R6_I, _R6_IINV = ROWS_SE3["I"], ROWS_SE3["IINV"]


# ---------------------------------------------------------------------------- shared pieces
@nb.njit(**_JIT, inline="always")
def _series_a(t2):
    """``sin t / t = sum_k (-t2)^k / (2k+1)!``, k = 0..9 (Horner in ``t2 = t^2``; the first term
    left out is below 3e-20 relative for ``t2 < 1``)."""
    a = -1.0 / 121645100408832000.0
    a = fma(a, t2, 1.0 / 355687428096000.0)
    a = fma(a, t2, -1.0 / 1307674368000.0)
    a = fma(a, t2, 1.0 / 6227020800.0)
    a = fma(a, t2, -1.0 / 39916800.0)
    a = fma(a, t2, 1.0 / 362880.0)
    a = fma(a, t2, -1.0 / 5040.0)
    a = fma(a, t2, 1.0 / 120.0)
    a = fma(a, t2, -1.0 / 6.0)
    return fma(a, t2, 1.0 / 1.0)


@nb.njit(**_JIT, inline="always")
def _series_b(t2):
    """``(1 - cos t) / t^2 = sum_k (-t2)^k / (2k+2)!``, k = 0..9 (as :func:`_series_a`)."""
    b = -1.0 / 2432902008176640000.0
    b = fma(b, t2, 1.0 / 6402373705728000.0)
    b = fma(b, t2, -1.0 / 20922789888000.0)
    b = fma(b, t2, 1.0 / 87178291200.0)
    b = fma(b, t2, -1.0 / 479001600.0)
    b = fma(b, t2, 1.0 / 3628800.0)
    b = fma(b, t2, -1.0 / 40320.0)
    b = fma(b, t2, 1.0 / 720.0)
    b = fma(b, t2, -1.0 / 24.0)
    return fma(b, t2, 1.0 / 2.0)


@nb.njit(**_JIT, inline="always")
def _series_c(t2):
    """``(t - sin t) / t^3 = sum_k (-t2)^k / (2k+3)!``, k = 0..9 (as :func:`_series_a`)."""
    c = -1.0 / 51090942171709440000.0
    c = fma(c, t2, 1.0 / 121645100408832000.0)
    c = fma(c, t2, -1.0 / 355687428096000.0)
    c = fma(c, t2, 1.0 / 1307674368000.0)
    c = fma(c, t2, -1.0 / 6227020800.0)
    c = fma(c, t2, 1.0 / 39916800.0)
    c = fma(c, t2, -1.0 / 362880.0)
    c = fma(c, t2, 1.0 / 5040.0)
    c = fma(c, t2, -1.0 / 120.0)
    return fma(c, t2, 1.0 / 6.0)


@nb.njit(**_JIT, inline="always")
def _series(t2):
    """``(sin t / t, (1 - cos t) / t^2)`` for ``t2 = t^2 < 1`` (SO(3), SE(2))."""
    return _series_a(t2), _series_b(t2)


@nb.njit(**_JIT, inline="always")
def _series_se3(t2):
    """``(sin t / t, (1 - cos t) / t^2, (t - sin t) / t^3)`` for ``t2 = t^2 < 1`` (SE(3)), the
    first as ``1 - t2 c`` from the third (the identity ``sin t / t = 1 - t^2 (t - sin t) / t^3``:
    one fused multiply-add where its own series takes ten; ``t2 c <= 1/6``, so ``c``'s rounding
    enters at a sixth of its size)."""
    b, c = _series_b(t2), _series_c(t2)
    return fma(-t2, c, 1.0), b, c


@nb.njit(**_JIT, inline="always")
def _dot3(a0, a1, a2, b0, b1, b2):
    """``a . b`` as ``fma(a2, b2, fma(a1, b1, a0 b0))``."""
    return fma(a2, b2, fma(a1, b1, a0 * b0))


@nb.njit(**_JIT, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    """``a x b``, each component ``fma(a_i, b_j, -(a_j b_i))``."""
    return fma(a1, b2, -(a2 * b1)), fma(a2, b0, -(a0 * b2)), fma(a0, b1, -(a1 * b0))


@nb.njit(**_JIT, inline="always")
def _rotation(W, e, a, b, t2, w0, w1, w2):
    """Rodrigues ``R = I + a [w] + b [w]^2`` into rows ``e .. e + 8`` (row-major) at index ``e``,
    with ``[w]^2 = w w^T - t2 I`` (``t2 = |w|^2``): the diagonal ``(1 - b t2) + b w_i^2``."""
    bw0, bw1, bw2 = b * w0, b * w1, b * w2
    co = fma(-b, t2, 1.0)  # cos t
    b01, b02, b12 = bw0 * w1, bw0 * w2, bw1 * w2
    W[e] = fma(bw0, w0, co)
    W[e + _B] = fma(-a, w2, b01)
    W[e + 2 * _B] = fma(a, w1, b02)
    W[e + 3 * _B] = fma(a, w2, b01)
    W[e + 4 * _B] = fma(bw1, w1, co)
    W[e + 5 * _B] = fma(-a, w0, b12)
    W[e + 6 * _B] = fma(-a, w1, b02)
    W[e + 7 * _B] = fma(a, w0, b12)
    W[e + 8 * _B] = fma(bw2, w2, co)


@nb.njit(**_JIT, inline="always")
def _rows9(W, e):
    return (
        W[e], W[e + _B], W[e + 2 * _B], W[e + 3 * _B], W[e + 4 * _B],
        W[e + 5 * _B], W[e + 6 * _B], W[e + 7 * _B], W[e + 8 * _B],
    )  # fmt: skip


#: atan's rational approximation on ``|u| <= tan(pi/8)`` (Cephes): ``atan u = u + u z P(z) / Q(z)``,
#: ``z = u^2``; ``P``'s coefficients from ``z^4`` down to 1, ``Q``'s (monic, ``z^5`` left out) likewise.
ATAN_P = (
    -8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
    -1.228866684490136173410e2, -6.485021904942025371773e1,
)  # fmt: skip
ATAN_Q = (
    2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
    4.853903996359136964868e2, 1.945506571482613964425e2,
)  # fmt: skip
TAN_PI_8 = 0.41421356237309503
#: pi/4 as ``PI_4 + PI_4_LO`` (``PI_4`` the nearest double, ``PI_4_LO`` the rest)
PI_4, PI_4_LO = 0.7853981633974483, 3.061616997868383e-17


@nb.njit(**_JIT, inline="always")
def atan2(y, x):
    """``atan2(y, x)`` in ``[-pi, pi]``, within 3 ulp of libm's (``tests/test_kernel_atan2.py``) and
    several times faster than its call (the task kernels' pose errors use it).

    Reduction to ``t = min(|x|, |y|) / max(|x|, |y|)`` in ``[0, 1]``, then to ``|u| <= tan(pi/8)``
    by ``atan t = pi/4 + atan((t - 1) / (t + 1))``; ``atan u = u + u z P(z) / Q(z)``, ``z = u^2``,
    with Cephes' degree-4/5 rational approximation; the quadrant from the signs (of ``x``
    including ``-0.0``, as libm: ``atan2(+-0, -0) = +-pi``). NaN in, NaN out.
    """
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    num = ax if swap else ay
    den = ay if swap else ax
    t = num / den if den != 0.0 else 0.0  # den is 0 only when both are; NaN stays NaN
    reduce = t > TAN_PI_8
    u = (t - 1.0) / (t + 1.0) if reduce else t
    z = u * u
    p = ATAN_P[0] * z + ATAN_P[1]
    p = p * z + ATAN_P[2]
    p = p * z + ATAN_P[3]
    p = p * z + ATAN_P[4]
    q = z + ATAN_Q[0]
    q = q * z + ATAN_Q[1]
    q = q * z + ATAN_Q[2]
    q = q * z + ATAN_Q[3]
    q = q * z + ATAN_Q[4]
    r = u + u * (z * p / q)
    if reduce:
        r = PI_4 + (r + PI_4_LO)
    if swap:  # pi/2 - r (the multiples of PI_4 and PI_4_LO are exact)
        r = 2.0 * PI_4 - r + 2.0 * PI_4_LO
    if math.copysign(1.0, x) < 0.0:
        r = 4.0 * PI_4 - r + 4.0 * PI_4_LO
    return -r if math.copysign(1.0, y) < 0.0 else r


# ---------------------------------------------------------------------------- SO(3), SE(2)
@nb.njit(**_JIT, inline="always")
def _exp3(code, W, j, a, b, t2, w0, w1, w2):
    """exp of ``(w0, w1, w2)`` into the ``E`` rows of lane ``j`` from the coefficients ``a = sin t
    / t``, ``b = (1 - cos t) / t^2`` (SO(3): Rodrigues; SE(2): as ``SE2.exp``, ``t = w0``)."""
    e = _R3_E * _B + j
    if code == 0:
        _rotation(W, e, a, b, t2, w0, w1, w2)
    else:
        c = w0 * b
        ct, st = fma(-c, w0, 1.0), w0 * a
        W[e] = ct
        W[e + _B] = -st
        W[e + 2 * _B] = fma(a, w1, -(c * w2))
        W[e + 3 * _B] = st
        W[e + 4 * _B] = ct
        W[e + 5 * _B] = fma(c, w1, a * w2)
        W[e + 6 * _B] = 0.0
        W[e + 7 * _B] = 0.0
        W[e + 8 * _B] = 1.0


@nb.njit(**_JIT, inline="always")
def _exp3_series(code, W, j):
    """The series exponential of lane ``j``'s ``TH`` into ``E``; its squared angle into ``T2``."""
    w0, w1, w2 = W[_R3_TH * _B + j], W[(_R3_TH + 1) * _B + j], W[(_R3_TH + 2) * _B + j]
    t2 = fma(w2, w2, fma(w1, w1, w0 * w0)) if code == 0 else w0 * w0
    W[_R3_T2 * _B + j] = t2
    a, b = _series(t2)
    _exp3(code, W, j, a, b, t2, w0, w1, w2)


@nb.njit(**_JIT, inline="always")
def _any_outside(W, row, nb_):
    """Whether a lane's squared angle (row ``row``) is outside the series' range (NaN counts)."""
    outside = False
    for j in range(nb_):
        outside = outside | (not W[row * _B + j] < _SERIES_T2)
    return outside


@nb.njit(**_JIT)
def _exp3_fix(code, W, nb_):
    """The closed-form exponential in the lanes whose angle is outside the series' range.

    The pass is entered only when such a lane exists: in the loop, whose ``sin``/``cos`` LLVM may
    evaluate in every lane and select (if-conversion), they would cost more than the integrator's
    whole stage."""
    if not _any_outside(W, _R3_T2, nb_):
        return
    for j in range(nb_):
        t2 = W[_R3_T2 * _B + j]
        if not t2 < _SERIES_T2:
            th = _R3_TH * _B + j
            w0, w1, w2 = W[th], W[th + _B], W[th + 2 * _B]
            if code == 0:
                t = math.sqrt(t2)
                _exp3(code, W, j, math.sin(t) / t, (1.0 - math.cos(t)) / t2, t2, w0, w1, w2)
            else:
                s, c = math.sin(w0), math.cos(w0)
                e = _R3_E * _B + j
                W[e] = c
                W[e + _B] = -s
                W[e + 2 * _B] = (s * w1 - (1.0 - c) * w2) / w0
                W[e + 3 * _B] = s
                W[e + 4 * _B] = c
                W[e + 5 * _B] = ((1.0 - c) * w1 + s * w2) / w0


@nb.njit(**_JIT, inline="always")
def _bracket3(code, a0, a1, a2, b0, b1, b2):
    if code == 0:
        return _cross(a0, a1, a2, b0, b1, b2)
    return 0.0, fma(a2, b0, -(a0 * b2)), fma(a0, b1, -(a1 * b0))


@nb.njit(**_JIT, inline="always")
def _Ad_T3(code, E, l0, l1, l2):
    """``Ad_E^T lam`` for ``E`` a 9-tuple (row-major)."""
    if code == 0:
        return (
            _dot3(E[0], E[3], E[6], l0, l1, l2),
            _dot3(E[1], E[4], E[7], l0, l1, l2),
            _dot3(E[2], E[5], E[8], l0, l1, l2),
        )
    c, s, p1, p2 = E[0], E[3], E[2], E[5]
    return fma(-p1, l2, fma(p2, l1, l0)), fma(c, l1, s * l2), fma(-s, l1, c * l2)


@nb.njit(**_JIT, inline="always")
def _Ad_inv_T3(code, E, f0, f1, f2):
    """``Ad_{E^-1}^T f`` for ``E`` a 9-tuple."""
    if code == 0:
        return (
            _dot3(E[0], E[1], E[2], f0, f1, f2),
            _dot3(E[3], E[4], E[5], f0, f1, f2),
            _dot3(E[6], E[7], E[8], f0, f1, f2),
        )
    c, s, p1, p2 = E[0], E[3], E[2], E[5]
    q1 = -fma(c, p1, s * p2)
    q2 = fma(s, p1, -(c * p2))
    return fma(-q1, f2, fma(q2, f1, f0)), fma(c, f1, -(s * f2)), fma(s, f1, c * f2)


@nb.njit(**_JIT, inline="always")
def _matvec3(M, v0, v1, v2):
    return (
        _dot3(M[0, 0], M[0, 1], M[0, 2], v0, v1, v2),
        _dot3(M[1, 0], M[1, 1], M[1, 2], v0, v1, v2),
        _dot3(M[2, 0], M[2, 1], M[2, 2], v0, v1, v2),
    )


@nb.njit(**_JIT, inline="always")
def _mat3(lanes, M, W, row, j, v0, v1, v2):
    """``M v`` with the shared matrix ``M``, or (``lanes``, a literal) with lane ``j``'s matrix
    in the rows ``row .. row + 8`` (the same products in the same order)."""
    if lanes:
        q = row * _B + j
        return (
            _dot3(W[q], W[q + _B], W[q + 2 * _B], v0, v1, v2),
            _dot3(W[q + 3 * _B], W[q + 4 * _B], W[q + 5 * _B], v0, v1, v2),
            _dot3(W[q + 6 * _B], W[q + 7 * _B], W[q + 8 * _B], v0, v1, v2),
        )
    return _matvec3(M, v0, v1, v2)


@nb.njit(**_JIT, inline="always")
def _slopes3(code, lanes, Iinv, W, j):
    """A stage's slopes in lane ``j``: with ``xi = I^-1 Ad*_{exp theta} lambda``,
    ``(dexp^{-1}_{-theta} xi, Ad*_{exp -theta} F u)`` (``dexp^{-1}`` to third order, as RKMK4
    needs)."""
    E = _rows9(W, _R3_E * _B + j)
    m0, m1, m2 = _Ad_T3(
        code, E, W[_R3_LA * _B + j], W[(_R3_LA + 1) * _B + j], W[(_R3_LA + 2) * _B + j]
    )
    x0, x1, x2 = _mat3(lanes, Iinv, W, _R3_IINV, j, m0, m1, m2)
    t0, t1, t2 = W[_R3_TH * _B + j], W[(_R3_TH + 1) * _B + j], W[(_R3_TH + 2) * _B + j]
    c0, c1, c2 = _bracket3(code, t0, t1, t2, x0, x1, x2)  # [theta, xi]
    d0, d1, d2 = _bracket3(code, t0, t1, t2, c0, c1, c2)  # [theta, [theta, xi]]
    j0, j1, j2 = _Ad_inv_T3(
        code, E, W[_R3_F * _B + j], W[(_R3_F + 1) * _B + j], W[(_R3_F + 2) * _B + j]
    )
    q = 1.0 / 12.0
    return (
        fma(d0, q, fma(0.5, c0, x0)),
        fma(d1, q, fma(0.5, c1, x1)),
        fma(d2, q, fma(0.5, c2, x2)),
        j0, j1, j2,
    )  # fmt: skip


@nb.njit(**_JIT, inline="always")
def _integrate_block(code, lanes, I, Iinv, W, nb_, h, substeps):
    """The body of :func:`integrate_block` (``code`` and ``lanes`` literals)."""
    hh = 0.5 * h
    w6 = h / 6.0
    for _ in range(substeps):
        for j in range(nb_):
            v0, v1, v2 = W[_R3_X * _B + j], W[(_R3_X + 1) * _B + j], W[(_R3_X + 2) * _B + j]
            f0, f1, f2 = W[_R3_F * _B + j], W[(_R3_F + 1) * _B + j], W[(_R3_F + 2) * _B + j]
            L0, L1, L2 = _mat3(lanes, I, W, _R3_I, j, v0, v1, v2)
            W[_R3_L * _B + j], W[(_R3_L + 1) * _B + j], W[(_R3_L + 2) * _B + j] = L0, L1, L2
            # stage 1: theta = 0, so its slopes are (xi, F u)
            W[_R3_KS * _B + j], W[(_R3_KS + 1) * _B + j], W[(_R3_KS + 2) * _B + j] = v0, v1, v2
            W[_R3_JS * _B + j], W[(_R3_JS + 1) * _B + j], W[(_R3_JS + 2) * _B + j] = f0, f1, f2
            W[_R3_TH * _B + j], W[(_R3_TH + 1) * _B + j] = hh * v0, hh * v1
            W[(_R3_TH + 2) * _B + j] = hh * v2
            W[_R3_LA * _B + j], W[(_R3_LA + 1) * _B + j] = fma(hh, f0, L0), fma(hh, f1, L1)
            W[(_R3_LA + 2) * _B + j] = fma(hh, f2, L2)
            _exp3_series(code, W, j)
        _exp3_fix(code, W, nb_)
        for s in range(3):  # stages 2, 3, 4; each prepares the next exponential
            a = hh if s == 0 else h
            weight = 2.0 if s < 2 else 1.0
            for j in range(nb_):
                k0, k1, k2, j0, j1, j2 = _slopes3(code, lanes, Iinv, W, j)
                ks0 = fma(weight, k0, W[_R3_KS * _B + j])
                ks1 = fma(weight, k1, W[(_R3_KS + 1) * _B + j])
                ks2 = fma(weight, k2, W[(_R3_KS + 2) * _B + j])
                js0 = fma(weight, j0, W[_R3_JS * _B + j])
                js1 = fma(weight, j1, W[(_R3_JS + 1) * _B + j])
                js2 = fma(weight, j2, W[(_R3_JS + 2) * _B + j])
                W[_R3_KS * _B + j], W[(_R3_KS + 1) * _B + j], W[(_R3_KS + 2) * _B + j] = (
                    ks0,
                    ks1,
                    ks2,
                )
                W[_R3_JS * _B + j], W[(_R3_JS + 1) * _B + j], W[(_R3_JS + 2) * _B + j] = (
                    js0,
                    js1,
                    js2,
                )
                if s < 2:
                    u, t0, t1, t2, l0, l1, l2 = a, k0, k1, k2, j0, j1, j2
                else:  # the update: theta and lambda of the whole substep
                    u, t0, t1, t2, l0, l1, l2 = w6, ks0, ks1, ks2, js0, js1, js2
                W[_R3_TH * _B + j], W[(_R3_TH + 1) * _B + j] = u * t0, u * t1
                W[(_R3_TH + 2) * _B + j] = u * t2
                W[_R3_LA * _B + j] = fma(u, l0, W[_R3_L * _B + j])
                W[(_R3_LA + 1) * _B + j] = fma(u, l1, W[(_R3_L + 1) * _B + j])
                W[(_R3_LA + 2) * _B + j] = fma(u, l2, W[(_R3_L + 2) * _B + j])
                _exp3_series(code, W, j)
            _exp3_fix(code, W, nb_)
        for j in range(nb_):
            E = _rows9(W, _R3_E * _B + j)
            m0, m1, m2 = _Ad_T3(
                code, E, W[_R3_LA * _B + j], W[(_R3_LA + 1) * _B + j], W[(_R3_LA + 2) * _B + j]
            )
            W[_R3_X * _B + j], W[(_R3_X + 1) * _B + j], W[(_R3_X + 2) * _B + j] = _mat3(
                lanes, Iinv, W, _R3_IINV, j, m0, m1, m2
            )
            for r in range(3):
                q = (_R3_G + 3 * r) * _B + j
                g0, g1, g2 = W[q], W[q + _B], W[q + 2 * _B]
                W[q] = _dot3(g0, g1, g2, E[0], E[3], E[6])
                W[q + _B] = _dot3(g0, g1, g2, E[1], E[4], E[7])
                W[q + 2 * _B] = _dot3(g0, g1, g2, E[2], E[5], E[8])
            if code == 1:  # SE(2): renormalise the rotation (c, s) to unit length
                q = _R3_G * _B + j
                c, s_ = W[q], W[q + 3 * _B]
                f = fma(-0.5, fma(s_, s_, c * c), 1.5)
                c, s_ = c * f, s_ * f
                W[q], W[q + _B], W[q + 3 * _B], W[q + 4 * _B] = c, -s_, s_, c


@nb.njit(**_JIT)
def _integrate_so3(I, Iinv, W, nb_, h, substeps):
    _integrate_block(0, False, I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT)
def _integrate_se2(I, Iinv, W, nb_, h, substeps):
    _integrate_block(1, False, I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT)
def _integrate_so3_lanes(I, Iinv, W, nb_, h, substeps):
    _integrate_block(0, True, I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT)
def _integrate_se2_lanes(I, Iinv, W, nb_, h, substeps):
    _integrate_block(1, True, I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT)
def integrate_block(code, I, Iinv, W, nb_, h, substeps, lanes=False):
    """Advance lanes ``0 .. nb_ - 1`` of the block ``W`` (rows :data:`ROWS_3`) in place by
    ``substeps`` momentum-preserving RKMK4 steps of size ``h`` under the held force rows ``F``
    (``code`` 0: SO(3), 1: SE(2)).

    Per substep, with ``L = I xi`` and the stage slopes ``(k_s, j_s)`` of :func:`_slopes3` at
    ``(theta_s, lambda_s)``: ``(theta_1, lambda_1) = (0, L)``, ``(theta_s, lambda_s) = a_s (k_{s-1},
    j_{s-1}) + (0, L)`` with ``a_2 = a_3 = h/2``, ``a_4 = h``; then ``theta = h/6 (k_1 + 2 k_2 + 2 k_3
    + k_4)``, ``lambda = L + h/6 (j_1 + 2 j_2 + 2 j_3 + j_4)``, ``xi = I^-1 Ad*_{exp theta} lambda``
    and ``g = g exp theta`` (:func:`releq_gym.mechanics.integrator.rkmk4_step`). A compiled
    function per group (its closed forms folded in), called once per block: inlined into a larger
    kernel, LLVM vectorizes it less well (measured 2.5x slower).

    ``lanes``: every lane has its own system, ``I`` and ``I^{-1}`` in the rows ``ROWS_3["I"]``
    and ``ROWS_3["IINV"]`` (``W`` then has ``ROWS_3["LANES_WIDTH"]`` rows; the arguments ``I``,
    ``Iinv`` are not read). Each lane computes the same products in the same order as with a
    shared system of its values, so its numbers are the same bit for bit.
    """
    if lanes:
        if code == 0:
            _integrate_so3_lanes(I, Iinv, W, nb_, h, substeps)
        else:
            _integrate_se2_lanes(I, Iinv, W, nb_, h, substeps)
    elif code == 0:
        _integrate_so3(I, Iinv, W, nb_, h, substeps)
    else:
        _integrate_se2(I, Iinv, W, nb_, h, substeps)


# ---------------------------------------------------------------------------- SE(3), code 2
@nb.njit(**_JIT, inline="always")
def _exp_se3(W, j, a, b, c, t2):
    """exp of lane ``j``'s ``TH = (omega, v)`` into ``E``: ``R`` (Rodrigues) and ``V(omega) v =
    v + b (omega x v) + c omega x (omega x v)``, from ``a, b, c`` of :func:`_series_se3`."""
    th = _R6_TH * _B + j
    w0, w1, w2 = W[th], W[th + _B], W[th + 2 * _B]
    v0, v1, v2 = W[th + 3 * _B], W[th + 4 * _B], W[th + 5 * _B]
    e = _R6_E * _B + j
    _rotation(W, e, a, b, t2, w0, w1, w2)
    c0, c1, c2 = _cross(w0, w1, w2, v0, v1, v2)  # w x v
    d0, d1, d2 = _cross(w0, w1, w2, c0, c1, c2)  # w x (w x v)
    W[e + 9 * _B] = fma(c, d0, fma(b, c0, v0))
    W[e + 10 * _B] = fma(c, d1, fma(b, c1, v1))
    W[e + 11 * _B] = fma(c, d2, fma(b, c2, v2))


@nb.njit(**_JIT, inline="always")
def _exp_se3_series(W, j):
    th = _R6_TH * _B + j
    w0, w1, w2 = W[th], W[th + _B], W[th + 2 * _B]
    t2 = fma(w2, w2, fma(w1, w1, w0 * w0))
    W[_R6_T2 * _B + j] = t2
    a, b, c = _series_se3(t2)
    _exp_se3(W, j, a, b, c, t2)


@nb.njit(**_JIT)
def _exp_se3_fix(W, nb_):
    """:func:`_exp3_fix` on SE(3)."""
    if not _any_outside(W, _R6_T2, nb_):
        return
    for j in range(nb_):
        t2 = W[_R6_T2 * _B + j]
        if not t2 < _SERIES_T2:
            t = math.sqrt(t2)
            a = math.sin(t) / t
            _exp_se3(W, j, a, (1.0 - math.cos(t)) / t2, (1.0 - a) / t2, t2)


@nb.njit(**_JIT, inline="always")
def _vec6(W, row, j):
    q = row * _B + j
    return W[q], W[q + _B], W[q + 2 * _B], W[q + 3 * _B], W[q + 4 * _B], W[q + 5 * _B]


@nb.njit(**_JIT, inline="always")
def _set6(W, row, j, x0, x1, x2, x3, x4, x5):
    q = row * _B + j
    W[q], W[q + _B], W[q + 2 * _B] = x0, x1, x2
    W[q + 3 * _B], W[q + 4 * _B], W[q + 5 * _B] = x3, x4, x5


@nb.njit(**_JIT, inline="always")
def _dot6v(a0, a1, a2, a3, a4, a5, x0, x1, x2, x3, x4, x5):
    """``a . x`` left to right, one fused multiply-add per term after the first."""
    return fma(a5, x5, fma(a4, x4, fma(a3, x3, fma(a2, x2, fma(a1, x1, a0 * x0)))))


@nb.njit(**_JIT, inline="always")
def _matvec6(M, x0, x1, x2, x3, x4, x5):
    return (
        _dot6v(M[0, 0], M[0, 1], M[0, 2], M[0, 3], M[0, 4], M[0, 5], x0, x1, x2, x3, x4, x5),
        _dot6v(M[1, 0], M[1, 1], M[1, 2], M[1, 3], M[1, 4], M[1, 5], x0, x1, x2, x3, x4, x5),
        _dot6v(M[2, 0], M[2, 1], M[2, 2], M[2, 3], M[2, 4], M[2, 5], x0, x1, x2, x3, x4, x5),
        _dot6v(M[3, 0], M[3, 1], M[3, 2], M[3, 3], M[3, 4], M[3, 5], x0, x1, x2, x3, x4, x5),
        _dot6v(M[4, 0], M[4, 1], M[4, 2], M[4, 3], M[4, 4], M[4, 5], x0, x1, x2, x3, x4, x5),
        _dot6v(M[5, 0], M[5, 1], M[5, 2], M[5, 3], M[5, 4], M[5, 5], x0, x1, x2, x3, x4, x5),
    )


@nb.njit(**_JIT, inline="always")
def _dot6(W, q, x0, x1, x2, x3, x4, x5):
    """Row ``q`` of a lane's matrix times ``x`` (left to right, as :func:`_matvec6`)."""
    return _dot6v(
        W[q], W[q + _B], W[q + 2 * _B], W[q + 3 * _B], W[q + 4 * _B], W[q + 5 * _B],
        x0, x1, x2, x3, x4, x5,
    )  # fmt: skip


@nb.njit(**_JIT, inline="always")
def _mv6(diagonal, lanes, M, W, row, j, x0, x1, x2, x3, x4, x5):
    """``M x``; with ``diagonal`` (a literal) only the diagonal's six products; with ``lanes`` (a
    literal) lane ``j``'s matrix from the rows ``row .. row + 35`` (row-major; the same products in
    the same order)."""
    if lanes:
        q = row * _B + j
        if diagonal:
            return (
                W[q] * x0, W[q + 7 * _B] * x1, W[q + 14 * _B] * x2,
                W[q + 21 * _B] * x3, W[q + 28 * _B] * x4, W[q + 35 * _B] * x5,
            )  # fmt: skip
        return (
            _dot6(W, q, x0, x1, x2, x3, x4, x5),
            _dot6(W, q + 6 * _B, x0, x1, x2, x3, x4, x5),
            _dot6(W, q + 12 * _B, x0, x1, x2, x3, x4, x5),
            _dot6(W, q + 18 * _B, x0, x1, x2, x3, x4, x5),
            _dot6(W, q + 24 * _B, x0, x1, x2, x3, x4, x5),
            _dot6(W, q + 30 * _B, x0, x1, x2, x3, x4, x5),
        )
    if diagonal:
        return M[0, 0] * x0, M[1, 1] * x1, M[2, 2] * x2, M[3, 3] * x3, M[4, 4] * x4, M[5, 5] * x5
    return _matvec6(M, x0, x1, x2, x3, x4, x5)


@nb.njit(**_JIT, inline="always")
def _Ad_T_se3(E, l0, l1, l2, m0, m1, m2):
    """``Ad_E^T lam = (R^T (lam_w + lam_v x p), R^T lam_v)`` for ``E`` a 12-tuple."""
    p0, p1, p2 = E[9], E[10], E[11]
    q0 = fma(-m2, p1, fma(m1, p2, l0))
    q1 = fma(-m0, p2, fma(m2, p0, l1))
    q2 = fma(-m1, p0, fma(m0, p1, l2))
    return (
        _dot3(E[0], E[3], E[6], q0, q1, q2),
        _dot3(E[1], E[4], E[7], q0, q1, q2),
        _dot3(E[2], E[5], E[8], q0, q1, q2),
        _dot3(E[0], E[3], E[6], m0, m1, m2),
        _dot3(E[1], E[4], E[7], m0, m1, m2),
        _dot3(E[2], E[5], E[8], m0, m1, m2),
    )


@nb.njit(**_JIT, inline="always")
def _Ad_inv_T_se3(E, f0, f1, f2, f3, f4, f5):
    """``Ad_{E^-1}^T f = (R f_w + p x (R f_v), R f_v)``."""
    a0 = _dot3(E[0], E[1], E[2], f0, f1, f2)
    a1 = _dot3(E[3], E[4], E[5], f0, f1, f2)
    a2 = _dot3(E[6], E[7], E[8], f0, f1, f2)
    r0 = _dot3(E[0], E[1], E[2], f3, f4, f5)
    r1 = _dot3(E[3], E[4], E[5], f3, f4, f5)
    r2 = _dot3(E[6], E[7], E[8], f3, f4, f5)
    p0, p1, p2 = E[9], E[10], E[11]
    return (
        fma(-p2, r1, fma(p1, r2, a0)),
        fma(-p0, r2, fma(p2, r0, a1)),
        fma(-p1, r0, fma(p0, r1, a2)),
        r0, r1, r2,
    )  # fmt: skip


@nb.njit(**_JIT, inline="always")
def _bracket_se3(w0, w1, w2, v0, v1, v2, x0, x1, x2, y0, y1, y2):
    """``[a, b] = (w_a x w_b, v_a x w_b + w_a x v_b)``."""
    a0, a1, a2 = _cross(w0, w1, w2, x0, x1, x2)
    return (
        a0, a1, a2,
        fma(-w2, y1, fma(w1, y2, fma(-v2, x1, v1 * x2))),
        fma(-w0, y2, fma(w2, y0, fma(-v0, x2, v2 * x0))),
        fma(-w1, y0, fma(w0, y1, fma(-v1, x0, v0 * x1))),
    )  # fmt: skip


@nb.njit(**_JIT, inline="always")
def _E12(W, j):
    e = _R6_E * _B + j
    return (
        W[e], W[e + _B], W[e + 2 * _B], W[e + 3 * _B], W[e + 4 * _B], W[e + 5 * _B],
        W[e + 6 * _B], W[e + 7 * _B], W[e + 8 * _B], W[e + 9 * _B], W[e + 10 * _B],
        W[e + 11 * _B],
    )  # fmt: skip


@nb.njit(**_JIT, inline="always")
def _slopes_se3(diagonal, lanes, Iinv, W, j):
    """:func:`_slopes3` on SE(3)."""
    E = _E12(W, j)
    l0, l1, l2, l3, l4, l5 = _vec6(W, _R6_LA, j)
    m0, m1, m2, m3, m4, m5 = _Ad_T_se3(E, l0, l1, l2, l3, l4, l5)
    x0, x1, x2, x3, x4, x5 = _mv6(diagonal, lanes, Iinv, W, _R6_IINV, j, m0, m1, m2, m3, m4, m5)
    t0, t1, t2, t3, t4, t5 = _vec6(W, _R6_TH, j)
    c0, c1, c2, c3, c4, c5 = _bracket_se3(t0, t1, t2, t3, t4, t5, x0, x1, x2, x3, x4, x5)
    d0, d1, d2, d3, d4, d5 = _bracket_se3(t0, t1, t2, t3, t4, t5, c0, c1, c2, c3, c4, c5)
    f0, f1, f2, f3, f4, f5 = _vec6(W, _R6_F, j)
    j0, j1, j2, j3, j4, j5 = _Ad_inv_T_se3(E, f0, f1, f2, f3, f4, f5)
    q = 1.0 / 12.0
    return (
        fma(d0, q, fma(0.5, c0, x0)), fma(d1, q, fma(0.5, c1, x1)),
        fma(d2, q, fma(0.5, c2, x2)), fma(d3, q, fma(0.5, c3, x3)),
        fma(d4, q, fma(0.5, c4, x4)), fma(d5, q, fma(0.5, c5, x5)),
        j0, j1, j2, j3, j4, j5,
    )  # fmt: skip


@nb.njit(**_JIT)
def inertia_is_diagonal(I, Iinv):
    """Whether every off-diagonal entry of ``I`` and ``I^{-1}`` is zero (a system constant: the
    callers compute it once, for the ``diagonal`` flag of :func:`integrate_block_se3`)."""
    n = I.shape[0]
    for r in range(n):
        for c in range(n):
            if r != c and (I[r, c] != 0.0 or Iinv[r, c] != 0.0):
                return False
    return True


@nb.njit(**_JIT)
def integrate_block_se3(I, Iinv, W, nb_, h, substeps, lanes=False, diagonal=False):
    """:func:`integrate_block` on SE(3) (rows :data:`ROWS_SE3`; ``g = (R, p)``, ``p += R V v``).

    ``diagonal`` (:func:`inertia_is_diagonal` of the shared matrices, or of every lane's with
    ``lanes``): a diagonal inertia (the body frame on the principal axes, as the underwater
    vehicle's) takes a compiled variant whose products with ``I`` and ``I^{-1}`` are the
    diagonal's six (a fifth of the arithmetic; the same numbers but for the sign of a zero and an
    infinite velocity's NaN).

    ``lanes``: every lane's ``I`` and ``I^{-1}`` from the rows ``ROWS_SE3["I"]`` and
    ``ROWS_SE3["IINV"]`` (as :func:`integrate_block`)."""
    if lanes:
        if diagonal:
            _integrate_se3_lanes_diagonal(I, Iinv, W, nb_, h, substeps)
        else:
            _integrate_se3_lanes_full(I, Iinv, W, nb_, h, substeps)
        return
    if diagonal:
        _integrate_se3_diagonal(I, Iinv, W, nb_, h, substeps)
    else:
        _integrate_se3_full(I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT)
def _integrate_se3_diagonal(I, Iinv, W, nb_, h, substeps):
    _integrate_se3(True, False, I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT)
def _integrate_se3_full(I, Iinv, W, nb_, h, substeps):
    _integrate_se3(False, False, I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT)
def _integrate_se3_lanes_diagonal(I, Iinv, W, nb_, h, substeps):
    _integrate_se3(True, True, I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT)
def _integrate_se3_lanes_full(I, Iinv, W, nb_, h, substeps):
    _integrate_se3(False, True, I, Iinv, W, nb_, h, substeps)


@nb.njit(**_JIT, inline="always")
def _integrate_se3(diagonal, lanes, I, Iinv, W, nb_, h, substeps):
    """The body of :func:`integrate_block_se3` (``diagonal`` and ``lanes`` literals)."""
    hh = 0.5 * h
    w6 = h / 6.0
    for _ in range(substeps):
        for j in range(nb_):
            v0, v1, v2, v3, v4, v5 = _vec6(W, _R6_X, j)
            f0, f1, f2, f3, f4, f5 = _vec6(W, _R6_F, j)
            L0, L1, L2, L3, L4, L5 = _mv6(diagonal, lanes, I, W, _R6_I, j, v0, v1, v2, v3, v4, v5)
            _set6(W, _R6_L, j, L0, L1, L2, L3, L4, L5)
            _set6(W, _R6_KS, j, v0, v1, v2, v3, v4, v5)
            _set6(W, _R6_JS, j, f0, f1, f2, f3, f4, f5)
            _set6(W, _R6_TH, j, hh * v0, hh * v1, hh * v2, hh * v3, hh * v4, hh * v5)
            _set6(
                W, _R6_LA, j,
                fma(hh, f0, L0), fma(hh, f1, L1), fma(hh, f2, L2),
                fma(hh, f3, L3), fma(hh, f4, L4), fma(hh, f5, L5),
            )  # fmt: skip
            _exp_se3_series(W, j)
        _exp_se3_fix(W, nb_)
        for s in range(3):
            a = hh if s == 0 else h
            weight = 2.0 if s < 2 else 1.0
            for j in range(nb_):
                k0, k1, k2, k3, k4, k5, j0, j1, j2, j3, j4, j5 = _slopes_se3(
                    diagonal, lanes, Iinv, W, j
                )
                a0, a1, a2, a3, a4, a5 = _vec6(W, _R6_KS, j)
                ks0, ks1, ks2 = fma(weight, k0, a0), fma(weight, k1, a1), fma(weight, k2, a2)
                ks3, ks4, ks5 = fma(weight, k3, a3), fma(weight, k4, a4), fma(weight, k5, a5)
                a0, a1, a2, a3, a4, a5 = _vec6(W, _R6_JS, j)
                js0, js1, js2 = fma(weight, j0, a0), fma(weight, j1, a1), fma(weight, j2, a2)
                js3, js4, js5 = fma(weight, j3, a3), fma(weight, j4, a4), fma(weight, j5, a5)
                _set6(W, _R6_KS, j, ks0, ks1, ks2, ks3, ks4, ks5)
                _set6(W, _R6_JS, j, js0, js1, js2, js3, js4, js5)
                if s < 2:
                    u, t0, t1, t2, t3, t4, t5 = a, k0, k1, k2, k3, k4, k5
                    l0, l1, l2, l3, l4, l5 = j0, j1, j2, j3, j4, j5
                else:
                    u, t0, t1, t2, t3, t4, t5 = w6, ks0, ks1, ks2, ks3, ks4, ks5
                    l0, l1, l2, l3, l4, l5 = js0, js1, js2, js3, js4, js5
                _set6(W, _R6_TH, j, u * t0, u * t1, u * t2, u * t3, u * t4, u * t5)
                L0, L1, L2, L3, L4, L5 = _vec6(W, _R6_L, j)
                _set6(
                    W, _R6_LA, j,
                    fma(u, l0, L0), fma(u, l1, L1), fma(u, l2, L2),
                    fma(u, l3, L3), fma(u, l4, L4), fma(u, l5, L5),
                )  # fmt: skip
                _exp_se3_series(W, j)
            _exp_se3_fix(W, nb_)
        for j in range(nb_):
            E = _E12(W, j)
            l0, l1, l2, l3, l4, l5 = _vec6(W, _R6_LA, j)
            m0, m1, m2, m3, m4, m5 = _Ad_T_se3(E, l0, l1, l2, l3, l4, l5)
            x0, x1, x2, x3, x4, x5 = _mv6(
                diagonal, lanes, Iinv, W, _R6_IINV, j, m0, m1, m2, m3, m4, m5
            )
            _set6(W, _R6_X, j, x0, x1, x2, x3, x4, x5)
            for r in range(3):
                q = (_R6_G + 4 * r) * _B + j
                g0, g1, g2 = W[q], W[q + _B], W[q + 2 * _B]
                p = q + 3 * _B
                W[p] += _dot3(g0, g1, g2, E[9], E[10], E[11])
                W[q] = _dot3(g0, g1, g2, E[0], E[3], E[6])
                W[q + _B] = _dot3(g0, g1, g2, E[1], E[4], E[7])
                W[q + 2 * _B] = _dot3(g0, g1, g2, E[2], E[5], E[8])


# ---------------------------------------------------------------------------- batch-major API
@nb.njit(**_JIT)
def rkmk4_batch(code, I, Iinv, g, xi, Fu, dt, substeps):
    """In place: advance every ``(g[i], xi[i])`` by ``dt`` under the force ``Fu[i]`` (held), in
    ``substeps`` RKMK4 steps (``g: (N, k, k)``, ``xi, Fu: (N, n)``), block by block."""
    h = dt / substeps
    N = g.shape[0]
    if code == SE3_CODE:
        W = np.empty(_R6_WIDTH * _B)
        diagonal = inertia_is_diagonal(I, Iinv)
        for i0 in range(0, N, _B):
            nb_ = min(_B, N - i0)
            for j in range(nb_):
                for r in range(3):
                    for c in range(4):
                        W[(_R6_G + 4 * r + c) * _B + j] = g[i0 + j, r, c]
                for r in range(6):
                    W[(_R6_X + r) * _B + j] = xi[i0 + j, r]
                    W[(_R6_F + r) * _B + j] = Fu[i0 + j, r]
            integrate_block_se3(I, Iinv, W, nb_, h, substeps, False, diagonal)
            for j in range(nb_):
                for r in range(3):
                    for c in range(4):
                        g[i0 + j, r, c] = W[(_R6_G + 4 * r + c) * _B + j]
                for r in range(6):
                    xi[i0 + j, r] = W[(_R6_X + r) * _B + j]
        return
    W = np.empty(_R3_WIDTH * _B)
    for i0 in range(0, N, _B):
        nb_ = min(_B, N - i0)
        for j in range(nb_):
            for r in range(3):
                for c in range(3):
                    W[(_R3_G + 3 * r + c) * _B + j] = g[i0 + j, r, c]
                W[(_R3_X + r) * _B + j] = xi[i0 + j, r]
                W[(_R3_F + r) * _B + j] = Fu[i0 + j, r]
        integrate_block(code, I, Iinv, W, nb_, h, substeps)
        for j in range(nb_):
            for r in range(3):
                for c in range(3):
                    g[i0 + j, r, c] = W[(_R3_G + 3 * r + c) * _B + j]
                xi[i0 + j, r] = W[(_R3_X + r) * _B + j]


def kernel_arrays(system: MechanicalSystem) -> tuple[int, np.ndarray, np.ndarray]:
    """``(group.kernel_code, I, I^{-1})`` for the kernels (``I^{-1}`` from the system's cache)."""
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
