"""Definition 4 (convenient forcing frequencies) and the map ``lambda(Z)`` of Section III.

Definition 4 picks, for ``r = ceil(n/m)`` and ``(i, h)``, frequencies ``alpha_ih`` so that the
vectors ``v = int_0^{2 pi} Ad_{exp(s sigma xi_re)} b_i sin(alpha_ih s) ds`` are linearly
independent (Remark 5: it maximises the rank of ``calA_{sigma, alpha}``), and frequencies
``beta_ij`` distinct from them. The integrals are closed forms (``Ad_{exp(s sigma xi_re)} =
e^{s sigma ad_{xi_re}}`` in spectral form), so no quadrature is involved.

Span tolerance (Remark 6): a candidate ``v`` counts as lying in ``span(V)`` when its Euclidean
distance from ``span(V)`` is at most ``span_tol * scale_i`` with
``scale_i = 2 pi |b_i| |Ad|``, a bound on the
size of such a vector (``|Ad|`` is taken as ``max(1, |Ad_{exp(2 pi sigma xi_re)}|_F)``). The default ``span_tol = 1e-8`` only discards vectors that are rounding
noise or numerically negligible: a discarded component changes the first-order drift (8) by at
most ``eps * span_tol`` relative, far below the ``O(eps^3)`` accuracy of the primitives. Near
``sigma = 0`` the test flips (planar body: ``alpha_21 = 1`` for ``sigma != 0``, ``0`` at
``sigma = 0``); with this tolerance the flip happens at ``|sigma| ~ 1e-8``, where both choices
satisfy (8) to within ``1e-8``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .._numba import nb
from ..mechanics import MechanicalSystem
from .system_data import system_data

Array = np.ndarray

DEFAULT_SPAN_TOL = 1e-8


@functools.lru_cache(maxsize=64)
def upper_pairs(m: int) -> tuple[Array, Array]:
    """``np.triu_indices(m, 1)``: the pairs ``j < k`` in row-major order (read-only, cached)."""
    j, k = np.triu_indices(m, 1)
    j.setflags(write=False)
    k.setflags(write=False)
    return j, k


def lambda_of_Z(Z: Array) -> Array:
    """``lambda(Z)`` of Section III.

    ``lambda_jk = sign(Z_jk) sqrt|Z_jk|`` for ``j < k``, ``0`` for ``j = k`` and
    ``sqrt|Z_kj| / pi`` for ``j > k``; so that ``lambda_jk lambda_kj pi = Z_jk`` for ``j < k``.

    Args:
        Z: ``(m, m)`` (only the strict upper triangle is used).

    Returns:
        ``(m, m)``.
    """
    Z = np.asarray(Z, dtype=float)
    if Z.ndim != 2 or Z.shape[0] != Z.shape[1]:
        raise ValueError(f"Z must be square, got shape {Z.shape}")
    return _lambda_kernel(np.ascontiguousarray(Z))


@nb.njit(cache=True, nogil=True)
def _lambda_kernel(Z):  # pragma: no cover - compiled
    """The loop of :func:`lambda_of_Z` (IEEE ``sqrt``, ``copysign`` and division, as in Python)."""
    m = Z.shape[0]
    out = np.zeros((m, m))
    for j in range(m):
        for k in range(j + 1, m):
            z = Z[j, k]
            root = math.sqrt(abs(z))
            out[j, k] = math.copysign(root, z) if z != 0.0 else 0.0
            out[k, j] = root / math.pi
    return out


@nb.njit(cache=True, nogil=True)
def _select(candidates, r, thresholds):  # pragma: no cover - compiled
    """The loop of Definition 4 on ``candidates[omega - 1, :, i] = int Ad b_i sin(omega s) ds``.

    Sequential selection with Gram-Schmidt (applied twice) for the span test; then the ``beta_ij``
    (``i < j``) take the smallest free frequencies in increasing order of ``(i, j)``.
    """
    K, n, m = candidates.shape
    alpha = np.zeros((m, r), dtype=np.int64)
    A_matrix = np.zeros((n, r * m))
    taken = np.zeros(K + 1, dtype=np.bool_)
    basis = np.zeros((r * m, n))
    count = 0
    omega = 1
    for h in range(r):
        for i in range(m):
            if omega > K:
                break
            v = candidates[omega - 1, :, i].copy()
            residual = v.copy()
            for _ in range(2):
                for q in range(count):
                    dot = 0.0
                    for a in range(n):
                        dot += basis[q, a] * residual[a]
                    for a in range(n):
                        residual[a] -= dot * basis[q, a]
            distance = 0.0
            for a in range(n):
                distance += residual[a] * residual[a]
            distance = np.sqrt(distance)
            if distance > thresholds[i]:
                alpha[i, h] = omega
                A_matrix[:, i + h * m] = v
                taken[omega] = True
                for a in range(n):
                    basis[count, a] = residual[a] / distance
                count += 1
                omega += 1
    beta = np.zeros((m, m), dtype=np.int64)
    free = 1
    for i in range(m):
        for j in range(i + 1, m):
            while taken[free]:
                free += 1
            beta[i, j] = free
            beta[j, i] = free
            free += 1
    return alpha, A_matrix, beta


@dataclass(frozen=True)
class ForcingFrequencies:
    """The output of Definition 4 at one speed ``sigma``.

    Attributes:
        sigma: the speed.
        r: ``ceil(n / m)``.
        n_frequencies: ``K = r m + m (m - 1) / 2``; all frequencies lie in ``{0, ..., K}``.
        alpha: ``(m, r)`` integers ``alpha_ih`` (``0`` where the candidate was in the span).
        beta: ``(m, m)`` integers, symmetric, zero diagonal.
        A_matrix: ``calA_{sigma, alpha}``, ``(n, r m)``; column ``k + (h - 1) m`` (1-based) is
            ``int_0^{2 pi} Ad_{exp(s sigma xi_re)} b_k sin(alpha_kh s) ds``.
        Ad_sine_integrals: ``(K, n, n)``: ``int_0^{2 pi} Ad_{exp(s sigma xi_re)} sin(f s) ds`` for
            ``f = 1..K`` (reused for the right-hand side of (5)).
        span_tol: the tolerance of the span test (Remark 6).
    """

    sigma: float
    r: int
    n_frequencies: int
    alpha: Array
    beta: Array
    A_matrix: Array
    Ad_sine_integrals: Array
    span_tol: float


def forcing_frequencies(
    system: MechanicalSystem, sigma: float, span_tol: float = DEFAULT_SPAN_TOL
) -> ForcingFrequencies:
    """Definition 4: the forcing frequencies ``alpha``, ``beta`` and the matrix ``calA_{sigma,alpha}``.

    Args:
        system: a mechanical system with a relative equilibrium ``xi_re``.
        sigma: the speed along ``xi_re``.
        span_tol: relative tolerance of the span test (Remark 6, see the module docstring).

    Returns:
        A :class:`ForcingFrequencies`.

    Raises:
        ValueError: for a non-finite ``sigma`` or a non-positive ``span_tol``.
    """
    sigma = float(sigma)
    if not math.isfinite(sigma):
        raise ValueError(f"sigma must be finite, got {sigma}")
    if not (span_tol > 0.0 and math.isfinite(span_tol)):
        raise ValueError(f"span_tol must be positive, got {span_tol}")
    data = system_data(system)
    n, m = system.n, system.m
    r = -(-n // m)
    K = r * m + m * (m - 1) // 2
    two_pi = 2.0 * math.pi
    E = data.exp_ad.trig_integral(sigma, two_pi, np.arange(1, K + 1), "sin")  # (K, n, n)
    # the size of Ad_{exp(s sigma xi_re)} on [0, 2 pi]: Frobenius norm at s = 2 pi, at least 1
    end = data.exp_ad.single(two_pi * sigma)
    Ad_norm = max(1.0, math.sqrt(float((end * end).sum())))
    thresholds = span_tol * two_pi * data.B_column_norms * Ad_norm
    alpha, A_matrix, beta = _select(E @ data.B, r, thresholds)
    return ForcingFrequencies(
        sigma=sigma,
        r=r,
        n_frequencies=K,
        alpha=alpha,
        beta=beta,
        A_matrix=A_matrix,
        Ad_sine_integrals=E,
        span_tol=span_tol,
    )
