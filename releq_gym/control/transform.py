"""Lemma 3 (transformation of controls): ``F_Q`` and its inverse.

``F_Q[u](t) = int_0^t e^{Q (t - s)} u(s) ds`` maps ``C^0`` onto ``{w in C^1 : w(0) = 0}``; its
inverse is ``u = -Q w + w_dot``. With ``A_re B = B Q`` (Assumption 1) and ``w = F_{sigma Q}[u]``
one has ``bar{B u}^sigma(t) = B w(t)``, which is what lets Propositions 7 and 8 design ``w``
(trigonometric) and read off ``u``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .matrix_exponential import SpectralExponential
from .signals import AnalyticSignal

Array = np.ndarray


def F_Q_inverse(Q: Array, w: AnalyticSignal, check: bool = True) -> AnalyticSignal:
    """Lemma 3: ``u = F_Q^{-1}[w] = -Q w + w_dot`` (exact: ``w`` is analytic).

    Args:
        Q: ``(m, m)`` matrix (pass ``sigma * Q`` for ``F_{sigma Q}``).
        w: an analytic signal with ``w(0) = 0``.
        check: verify ``w(0) = 0`` (callers that build ``w`` from sines may skip it).

    Returns:
        The analytic signal ``u``.

    Raises:
        ValueError: if ``Q`` is not ``(m, m)`` for ``m = w.dim`` or ``w(0) != 0``.
    """
    Q = np.asarray(Q, dtype=float)
    if Q.shape != (w.dim, w.dim):
        raise ValueError(f"Q must be ({w.dim}, {w.dim}), got {Q.shape}")
    if not check:
        return (-Q) @ w + w.derivative()
    w0 = w(0.0)
    if np.abs(w0).max(initial=0.0) > 1e-12 * max(1.0, float(np.abs(w(1.0)).max(initial=0.0))):
        raise ValueError(f"Lemma 3: F_Q maps onto signals with w(0) = 0, got w(0) = {w0.tolist()}")
    return (-Q) @ w + w.derivative()


def F_Q(Q: Array, u: Callable[[Array], Array], t: Array, nodes: int = 64) -> Array:
    """Lemma 3: ``F_Q[u](t) = int_0^t e^{Q (t - s)} u(s) ds`` by Gauss-Legendre quadrature.

    The forward map is used to check the inverse; ``e^{Q tau}`` is the closed spectral form.

    Args:
        Q: ``(m, m)``.
        u: vectorised control, ``u(s)`` of shape ``(len(s), m)`` for an array ``s``.
        t: 1-D array of times ``>= 0``.
        nodes: Gauss-Legendre nodes per interval ``[0, t]``.

    Returns:
        ``(len(t), m)``.
    """
    Q = np.asarray(Q, dtype=float)
    expQ = SpectralExponential(Q)
    x, wts = np.polynomial.legendre.leggauss(nodes)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.zeros((t.shape[0], Q.shape[0]))
    for i, ti in enumerate(t):
        s = 0.5 * ti * (x + 1.0)
        E = expQ(ti - s)
        out[i] = 0.5 * ti * np.einsum("s,sij,sj->i", wts, E, u(s))
    return out
