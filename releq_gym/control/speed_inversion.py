"""Proposition 7 (``speed_inversion``): controls that change the velocity by ``eps^2 eta``.

Given ``sigma`` and ``eta``, the controls ``u^1 = F_{sigma Q}^{-1}[w^1]`` and
``u^2 = e^{sigma Q (t - 2 pi)} (chi + z) / (2 pi)`` satisfy

* (7)  ``-1/2 bar<bar b1^sigma : bar b1^sigma>^sigma(2 pi) + bar b2^sigma(2 pi) = eta``;
* (8)  ``bar{Ad_{exp(s sigma xi_re)} bar b1^sigma(s)}(2 pi) = 0``,

so that, by Proposition 2, applying ``u = eps u^1 + eps^2 u^2`` on ``[0, 2 pi]`` from
``xi(0) = sigma xi_re`` gives ``xi(2 pi) = sigma xi_re + eps^2 eta + O(eps^3)`` with no
first-order configuration drift.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..mechanics import MechanicalSystem
from .frequencies import DEFAULT_SPAN_TOL, ForcingFrequencies, forcing_frequencies, lambda_of_Z
from .signals import AnalyticSignal, TrigSeries
from .system_data import system_data
from .transform import F_Q_inverse

Array = np.ndarray

#: relative residual above which (5) or (6) is reported as unsolvable
SOLVE_TOL = 1e-6

ASSUMPTIONS = ("standing", "assumption_1", "assumption_2", "assumption_3")


@dataclass(frozen=True)
class SpeedInversion:
    """The output of :func:`speed_inversion` (Proposition 7).

    Attributes:
        sigma, eta: the inputs.
        z: ``(m,)`` and ``Z``: ``(m, m)`` (strictly upper triangular), the pseudoinverse solution of
            ``eta = sum_i z_i b_i - sum_{j<k} Z_jk <b_j : b_k>``.
        lam: ``lambda(Z)``.
        frequencies: Definition 4 at ``sigma`` (``alpha``, ``beta``, ``calA``).
        gamma: ``(m, r)``, ``gamma[i, h] = gamma_{i+1, h+1}`` solving (5).
        chi: ``(m,)`` solving (6).
        w1: ``w^1(t) = y(t) + sum_l gamma_jl sin(alpha_jl t)`` as an analytic signal.
        w1_sine_amplitudes: ``(K, m)``: ``w^1(t) = sum_f a[f - 1] sin(f t)``.
        u1, u2: the controls of Proposition 7 (analytic signals in ``R^m``).
        residual_5, residual_6: relative residuals of the linear solves (5) and (6).
    """

    sigma: float
    eta: Array
    z: Array
    Z: Array
    lam: Array
    frequencies: ForcingFrequencies
    gamma: Array
    chi: Array
    w1: AnalyticSignal
    w1_sine_amplitudes: Array
    u1: AnalyticSignal
    u2: AnalyticSignal
    residual_5: float
    residual_6: float
    B: Array

    @property
    def alpha(self) -> Array:
        return self.frequencies.alpha

    @property
    def beta(self) -> Array:
        return self.frequencies.beta

    def control(self, eps: float) -> AnalyticSignal:
        """``u = eps u^1 + eps^2 u^2`` on ``[0, 2 pi]`` (Proposition 2's input)."""
        return eps * self.u1 + (eps * eps) * self.u2

    def b1(self, t: Array) -> Array:
        """``b^1(t) = B u^1(t)``, shape ``(len(t), n)``."""
        return self.u1(np.atleast_1d(t)) @ self.B.T

    def b2(self, t: Array) -> Array:
        """``b^2(t) = B u^2(t)``, shape ``(len(t), n)``."""
        return self.u2(np.atleast_1d(t)) @ self.B.T


def decompose_eta(system: MechanicalSystem, eta: Array) -> tuple[Array, Array, float]:
    """Proposition 7: ``(z, Z)`` with ``eta = sum_i z_i b_i - sum_{j<k} Z_jk <b_j:b_k>`` (pseudoinverse).

    Returns:
        ``(z, Z, residual)`` with the relative residual of the representation.
    """
    data = system_data(system)
    m = system.m
    pairs = [(j, k) for j in range(m) for k in range(j + 1, m)]
    Phi = data.Phi
    coefficients = data.Phi_pinv @ eta
    z = coefficients[:m]
    Z = np.zeros((m, m))
    for (j, k), value in zip(pairs, coefficients[m:]):
        Z[j, k] = value
    residual = float(np.linalg.norm(Phi @ coefficients - eta)) / max(1.0, float(np.linalg.norm(eta)))
    return z, Z, residual


def speed_inversion(
    system: MechanicalSystem, sigma: float, eta: Array, span_tol: float = DEFAULT_SPAN_TOL
) -> SpeedInversion:
    """Proposition 7: ``speed_inversion(sigma, eta) = (b^1, b^2)``.

    Args:
        system: a mechanical system satisfying the standing assumption and Assumptions 1, 2, 3.
        sigma: the speed along ``xi_re`` at the start of the interval.
        eta: ``(n,)``, the desired second-order velocity change.
        span_tol: span tolerance of Definition 4 (Remark 6).

    Returns:
        A :class:`SpeedInversion` holding ``u^1``, ``u^2`` and every intermediate quantity.

    Raises:
        ValueError: naming the failing assumption, for bad ``sigma``/``eta``, or when (5) or (6)
            has no solution (relative residual above ``SOLVE_TOL``).
    """
    system.require(*ASSUMPTIONS)
    sigma = float(sigma)
    if not math.isfinite(sigma):
        raise ValueError(f"sigma must be finite, got {sigma}")
    eta = np.array(eta, dtype=float)
    if eta.shape != (system.n,) or not np.all(np.isfinite(eta)):
        raise ValueError(f"eta must be a finite vector of shape ({system.n},), got {eta!r}")
    data = system_data(system)
    B, S, n, m = data.B, data.S, system.n, system.m
    two_pi = 2.0 * math.pi

    z, Z, residual_eta = decompose_eta(system, eta)
    if residual_eta > SOLVE_TOL:
        raise ValueError(
            f"Proposition 7: eta = {eta.tolist()} is not in span{{b_i, <b_j:b_k>}} "
            f"(assumption 2), residual {residual_eta:.2e}"
        )
    lam = lambda_of_Z(Z)
    freq = forcing_frequencies(system, sigma, span_tol)
    K, r = freq.n_frequencies, freq.r

    # y_j(t) = sum_k lambda_jk sin(beta_jk t), as sine amplitudes on frequencies 1..K
    amplitudes = np.zeros((K, m))
    for j in range(m):
        for k in range(m):
            if j != k and lam[j, k] != 0.0:
                amplitudes[freq.beta[j, k] - 1, j] += lam[j, k]

    # (5): calA gamma = - int_0^{2pi} Ad_{exp(s sigma xi_re)} B y(s) ds, gamma_ih = 0 where alpha_ih = 0
    rhs5 = -np.einsum("fab,bj,fj->a", freq.Ad_sine_integrals, B, amplitudes)
    used = (freq.alpha.T.reshape(-1)) != 0  # column order k + (h-1) m
    gamma_flat = np.zeros(r * m)
    scale5 = two_pi * float(np.abs(B).max()) * max(1.0, float(np.abs(lam).max()))
    if used.any():
        solution, *_ = np.linalg.lstsq(freq.A_matrix[:, used], rhs5, rcond=None)
        gamma_flat[used] = solution
    residual_5 = float(np.linalg.norm(freq.A_matrix @ gamma_flat - rhs5)) / scale5
    if residual_5 > SOLVE_TOL:
        raise ValueError(
            f"Proposition 7 (5): the drift of y is not in the image of calA at sigma = {sigma} "
            f"(Definition 4), relative residual {residual_5:.2e}"
        )
    gamma = gamma_flat.reshape(r, m).T  # gamma[i, h]
    for i in range(m):
        for h in range(r):
            if freq.alpha[i, h] != 0:
                amplitudes[freq.alpha[i, h] - 1, i] += gamma[i, h]

    # (6): products w_j w_k as cosine series on frequencies 0..2K
    cos_coef = np.zeros((2 * K + 1, m, m))
    outer = 0.5 * np.einsum("fj,gk->fgjk", amplitudes, amplitudes)
    f_index = np.arange(1, K + 1)
    diff = np.abs(f_index[:, None] - f_index[None, :])
    total = f_index[:, None] + f_index[None, :]
    np.add.at(cos_coef, diff, outer)
    np.add.at(cos_coef, total, -outer)
    F_A = data.exp_A.trig_integral(sigma, two_pi, np.arange(2 * K + 1), "cos", reverse=True)
    G = np.einsum("vjk,vab->jkab", cos_coef, F_A)  # int e^{sigma A (2pi - s)} w_j w_k ds
    rhs6 = np.zeros(n)
    for j in range(m):
        rhs6 += 0.5 * G[j, j] @ S[j, j]
        for k in range(j + 1, m):
            rhs6 += (G[j, k] - two_pi * cos_coef[0, j, k] * np.eye(n)) @ S[j, k]
    chi, *_ = np.linalg.lstsq(B, rhs6, rcond=None)
    residual_6 = float(np.linalg.norm(B @ chi - rhs6)) / max(1.0, float(np.linalg.norm(rhs6)))
    if residual_6 > SOLVE_TOL:
        raise ValueError(
            f"Proposition 7 (6): the right-hand side is not in span{{b_i}} (assumptions 2, 3), "
            f"relative residual {residual_6:.2e}"
        )

    w1 = AnalyticSignal.trig(TrigSeries.sines(np.arange(1, K + 1), amplitudes))
    u1 = F_Q_inverse(sigma * data.Q, w1)
    constant = TrigSeries(np.zeros(1), np.zeros((1, m)), ((chi + z) / two_pi)[None, :])
    u2 = AnalyticSignal.exp_times(data.exp_Q, sigma, -two_pi, constant)
    eta.setflags(write=False)
    return SpeedInversion(
        sigma=sigma,
        eta=eta,
        z=z,
        Z=Z,
        lam=lam,
        frequencies=freq,
        gamma=gamma,
        chi=chi,
        w1=w1,
        w1_sine_amplitudes=amplitudes,
        u1=u1,
        u2=u2,
        residual_5=residual_5,
        residual_6=residual_6,
        B=B,
    )
