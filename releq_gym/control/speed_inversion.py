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
from dataclasses import dataclass, field

import numpy as np

from .._numba import nb
from ..mechanics import MechanicalSystem
from ..validation import finite, finite_array
from .frequencies import (
    DEFAULT_SPAN_TOL,
    ForcingFrequencies,
    forcing_frequencies,
    lambda_of_Z,
    upper_pairs,
)
from .signals import AnalyticSignal, TrigSeries, _Term
from .system_data import system_data
from .transform import F_Q_inverse

Array = np.ndarray

#: relative residual above which (5) or (6) is reported as unsolvable
SOLVE_TOL = 1e-6

ASSUMPTIONS = ("standing", "assumption_1", "assumption_2", "assumption_3")

_NU_0 = np.zeros(1)  # the frequency of the constant series (shared, read-only)
_NU_0.setflags(write=False)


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
        w1_sine_amplitudes: ``(K, m)``: ``w^1(t) = sum_f a[f - 1] sin(f t)``.
        w1, u1, u2 (properties): ``w^1`` and the controls of Proposition 7 as analytic signals in
            ``R^m``; :meth:`control` is the primitive's input ``eps u^1 + eps^2 u^2`` in two terms.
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
    w1_sine_amplitudes: Array
    residual_5: float
    residual_6: float
    B: Array
    system: MechanicalSystem = field(repr=False, compare=False)

    @property
    def w1(self) -> AnalyticSignal:
        """``w^1(t) = y(t) + sum_l gamma_jl sin(alpha_jl t)``."""
        a = self.w1_sine_amplitudes
        return AnalyticSignal.trig(TrigSeries.sines(np.arange(1, a.shape[0] + 1), a))

    @property
    def u1(self) -> AnalyticSignal:
        """``u^1 = F_{sigma Q}^{-1}[w^1]`` (Lemma 3), built on access."""
        return F_Q_inverse(self.sigma * system_data(self.system).Q_matrix, self.w1)

    @property
    def u2(self) -> AnalyticSignal:
        """``u^2(t) = e^{sigma Q (t - 2 pi)} (chi + z) / (2 pi)``, built on access."""
        m = self.z.shape[0]
        constant = TrigSeries(
            np.zeros(1), np.zeros((1, m)), ((self.chi + self.z) / (2 * math.pi))[None, :]
        )
        return AnalyticSignal.exp_times(
            system_data(self.system).exp_Q_form, self.sigma, -2 * math.pi, constant
        )

    @property
    def alpha(self) -> Array:
        return self.frequencies.alpha

    @property
    def beta(self) -> Array:
        return self.frequencies.beta

    def control(self, eps: float) -> AnalyticSignal:
        """``u = eps u^1 + eps^2 u^2`` on ``[0, 2 pi]`` (Proposition 2's input)."""
        # eps u1 = eps (-sigma Q w1 + w1_dot): one trigonometric series; eps^2 u2: one exponential term
        a = self.w1_sine_amplitudes  # (K, m)
        K, m = a.shape
        nu = np.arange(1.0, K + 1.0)
        data = system_data(self.system)
        trig = TrigSeries(nu, -eps * self.sigma * (a @ data.Q_matrix.T), eps * nu[:, None] * a)
        constant = TrigSeries(
            _NU_0,
            np.zeros((1, m)),
            ((eps * eps / (2.0 * math.pi)) * (self.chi + self.z))[None, :],
        )
        # AnalyticSignal.trig(trig) + AnalyticSignal.exp_times(exp_Q, sigma, -2 pi, constant)
        return AnalyticSignal(
            m,
            (
                _Term(None, None, 0.0, 0.0, trig),
                _Term(None, data.exp_Q_form, float(self.sigma), -2.0 * math.pi, constant),
            ),
        )

    def b1(self, t: Array) -> Array:
        """``b^1(t) = B u^1(t)``, shape ``(len(t), n)``."""
        return self.u1(np.atleast_1d(t)) @ self.B.T

    def b2(self, t: Array) -> Array:
        """``b^2(t) = B u^2(t)``, shape ``(len(t), n)``."""
        return self.u2(np.atleast_1d(t)) @ self.B.T


@dataclass(frozen=True)
class _SpeedTables:
    """What Proposition 7 needs at one ``sigma`` independently of ``eta`` (cached per system)."""

    frequencies: ForcingFrequencies
    used: Array  # columns of calA with alpha != 0
    A_used_pinv: Array | None
    AdB_flat: Array  # (n, K*m): [a, (f, j)] = (int Ad sin(f s) ds @ B)[a, j]
    FA_S: Array  # (2K+1 * m * m, n): int e^{sigma A (2pi - s)} cos(v s) ds @ <b_j:b_k>
    diff_matrix: Array  # (2K+1, K*K): cosine coefficients of sin(f s) sin(g s) products (x2)
    pair_weights_flat: Array  # (2K+1 * m * m,): 1 for j < k, 1/2 for j = k, 0 for j > k
    upper: Array  # (m, m): 1 for j < k
    # the amplitude updates of y (lambda_jk at row beta_jk - 1, column j; j != k, in row-major
    # order) and of gamma (gamma_ih at row alpha_ih - 1, column i; alpha_ih != 0, row-major)
    beta_pairs: tuple[Array, Array]
    beta_cells: tuple[Array, Array]
    alpha_pairs: tuple[Array, Array]
    alpha_cells: tuple[Array, Array]


_TABLE_LIMIT = 256


def _speed_tables(system: MechanicalSystem, sigma: float, span_tol: float) -> _SpeedTables:
    data = system_data(system)
    key = (sigma, span_tol)
    tables = data.tables.get(key)
    if tables is not None:
        return tables
    freq = forcing_frequencies(system, sigma, span_tol)
    m, K = system.m, freq.n_frequencies
    used = freq.alpha.T.reshape(-1) != 0  # column order k + (h-1) m
    if used.any():
        A_used = freq.A_matrix[:, used]
        A_used_pinv = np.linalg.solve(A_used.T @ A_used, A_used.T)  # columns independent (Def. 4)
    else:
        A_used_pinv = None
    AdB = freq.Ad_sine_integrals @ data.B  # (K, n, m)
    AdB_flat = AdB.transpose(1, 0, 2).reshape(system.n, -1)
    F_A = data.exp_A.trig_integral(sigma, 2.0 * math.pi, np.arange(2 * K + 1), "cos", reverse=True)
    FA_S = np.einsum("vab,jkb->vjka", F_A, data.S).reshape(-1, system.n)
    constant = data.tables.get(("products", K, m))
    if constant is None:
        f = np.arange(1, K + 1)
        diff = np.zeros((2 * K + 1, K, K))
        ff, gg = np.meshgrid(f, f, indexing="ij")
        np.add.at(diff, (np.abs(ff - gg), ff - 1, gg - 1), 1.0)
        np.add.at(diff, (ff + gg, ff - 1, gg - 1), -1.0)
        upper = np.triu(np.ones((m, m)), 1)
        constant = data.tables[("products", K, m)] = (
            diff.reshape(2 * K + 1, K * K),
            np.tile((upper + 0.5 * np.eye(m)).reshape(-1), 2 * K + 1),
            upper,
            np.nonzero(~np.eye(m, dtype=bool)),  # the pairs j != k in row-major order
        )
    jj, kk = constant[3]
    ii, hh = np.nonzero(freq.alpha != 0)
    tables = _SpeedTables(
        frequencies=freq,
        used=used,
        A_used_pinv=A_used_pinv,
        AdB_flat=AdB_flat,
        FA_S=FA_S,
        diff_matrix=constant[0],
        pair_weights_flat=constant[1],
        upper=constant[2],
        beta_pairs=(jj, kk),
        beta_cells=(freq.beta[jj, kk] - 1, jj),
        alpha_pairs=(ii, hh),
        alpha_cells=(freq.alpha[ii, hh] - 1, ii),
    )
    if len(data.tables) >= _TABLE_LIMIT:
        data.tables.clear()
    data.tables[key] = tables
    return tables


@nb.njit(cache=True, nogil=True)
def _half_products(a):  # pragma: no cover - compiled
    """``0.5 * (a[:, None, :, None] * a[None, :, None, :])`` reshaped to ``(K*K, m*m)``: the same
    two roundings per entry (the product, then the exact halving) in a compiled loop."""
    K, m = a.shape
    out = np.empty((K * K, m * m))
    for f in range(K):
        for g in range(K):
            for j in range(m):
                for k in range(m):
                    out[f * K + g, j * m + k] = 0.5 * (a[f, j] * a[g, k])
    return out


def decompose_eta(system: MechanicalSystem, eta: Array) -> tuple[Array, Array, float]:
    """Proposition 7: ``(z, Z)`` with ``eta = sum_i z_i b_i - sum_{j<k} Z_jk <b_j:b_k>`` (pseudoinverse).

    Returns:
        ``(z, Z, residual)`` with the relative residual of the representation.
    """
    data = system_data(system)
    m = system.m
    Phi = data.Phi
    coefficients = data.Phi_pinv @ eta
    z = coefficients[:m]
    Z = np.zeros((m, m))
    Z[upper_pairs(m)] = coefficients[m:]  # pairs j < k in row-major order
    d = Phi @ coefficients - eta
    residual = math.sqrt(float(d @ d)) / max(1.0, math.sqrt(float(eta @ eta)))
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
    data = system_data(system)
    data.require(system, ASSUMPTIONS)
    sigma = finite("sigma", sigma)
    eta = finite_array("eta", eta, (system.n,))
    B, S, n, m = data.B, data.S, system.n, system.m
    two_pi = 2.0 * math.pi

    z, Z, residual_eta = decompose_eta(system, eta)
    if residual_eta > SOLVE_TOL:
        raise ValueError(
            f"Proposition 7: eta = {eta.tolist()} is not in span{{b_i, <b_j:b_k>}} "
            f"(assumption 2), residual {residual_eta:.2e}"
        )
    lam = lambda_of_Z(Z)
    tables = _speed_tables(system, sigma, span_tol)
    freq = tables.frequencies
    K, r = freq.n_frequencies, freq.r

    # y_j(t) = sum_k lambda_jk sin(beta_jk t), as sine amplitudes on frequencies 1..K
    amplitudes = np.zeros((K, m))
    # amplitudes[beta_jk - 1, j] += lambda_jk over j != k (adding the zeros changes no entry)
    np.add.at(amplitudes, tables.beta_cells, lam[tables.beta_pairs])

    # (5): calA gamma = - int_0^{2pi} Ad_{exp(s sigma xi_re)} B y(s) ds, gamma_ih = 0 where alpha_ih = 0
    rhs5 = -(tables.AdB_flat @ amplitudes.reshape(-1))
    gamma_flat = np.zeros(r * m)
    scale5 = two_pi * data.B_max * max(1.0, float(np.abs(lam).max()))
    if tables.A_used_pinv is not None:
        gamma_flat[tables.used] = tables.A_used_pinv @ rhs5
    d = freq.A_matrix @ gamma_flat - rhs5
    residual_5 = math.sqrt(float(d @ d)) / scale5
    if residual_5 > SOLVE_TOL:
        raise ValueError(
            f"Proposition 7 (5): the drift of y is not in the image of calA at sigma = {sigma} "
            f"(Definition 4), relative residual {residual_5:.2e}"
        )
    gamma = gamma_flat.reshape(r, m).T  # gamma[i, h]
    # amplitudes[alpha_ih - 1, i] += gamma_ih where alpha_ih != 0
    np.add.at(amplitudes, tables.alpha_cells, gamma[tables.alpha_pairs])

    # (6): products w_j w_k as cosine series on frequencies 0..2K:
    # sin(f s) sin(g s) = (cos((f - g) s) - cos((f + g) s)) / 2
    outer = _half_products(amplitudes)  # ((f, g), (j, k)): w_f,j w_g,k / 2
    cos_coef = tables.diff_matrix @ outer  # (2K+1, m*m)
    # G[j, k] = int_0^{2pi} e^{sigma A (2pi - s)} w_j w_k ds  ->  contracted with <b_j:b_k>
    FS = tables.FA_S  # rows (v, j, k): F_A[v] @ S[j, k]
    weights = cos_coef.reshape(-1) * tables.pair_weights_flat
    rhs6 = weights @ FS
    rhs6 -= two_pi * (cos_coef[0].reshape(m, m) * tables.upper).reshape(-1) @ S.reshape(m * m, n)
    chi = data.B_pinv @ rhs6
    d = B @ chi - rhs6
    residual_6 = math.sqrt(float(d @ d)) / max(1.0, math.sqrt(float(rhs6 @ rhs6)))
    if residual_6 > SOLVE_TOL:
        raise ValueError(
            f"Proposition 7 (6): the right-hand side is not in span{{b_i}} (assumptions 2, 3), "
            f"relative residual {residual_6:.2e}"
        )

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
        w1_sine_amplitudes=amplitudes,
        residual_5=residual_5,
        residual_6=residual_6,
        B=B,
        system=system,
    )
