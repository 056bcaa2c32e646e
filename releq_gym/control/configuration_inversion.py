"""Proposition 8 (``configuration_inversion``): a second-order configuration change ``eps^2 B mu``.

With ``u^1 = 0`` and ``u^2 = F_{sigma Q}^{-1}[w^2]``, ``w^2(t) = e^{-sigma M t} mu sin^2(t) / pi``:

* ``-1/2 bar<bar b1^sigma : bar b1^sigma>^sigma(2 pi) + bar b2^sigma(2 pi) = 0`` (no velocity change);
* ``bar{Ad_{exp(s sigma xi_re)} bar b2^sigma(s)}(2 pi) = B mu`` (the configuration moves by
  ``eps^2 B mu`` relative to the relative equilibrium).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..mechanics import MechanicalSystem
from ..validation import finite, finite_array
from .signals import AnalyticSignal, TrigSeries, _Term
from .system_data import system_data
from .transform import F_Q_inverse

Array = np.ndarray

ASSUMPTIONS = ("assumption_1", "assumption_4")

# the frequencies of the control's two series (shared, read-only)
_NU_0_2 = np.array([0.0, 2.0])
_NU_2 = np.array([2.0])
_NU_0_2.setflags(write=False)
_NU_2.setflags(write=False)


@dataclass(frozen=True)
class ConfigurationInversion:
    """The output of :func:`configuration_inversion` (Proposition 8).

    Attributes:
        sigma, mu: the inputs.
        w2, u1, u2 (properties): ``w^2(t) = e^{-sigma M t} mu sin^2(t) / pi``, the zero signal and
            ``F_{sigma Q}^{-1}[w^2]``; :meth:`control` is the input ``eps^2 u^2`` in two terms.
    """

    sigma: float
    mu: Array
    B: Array
    system: MechanicalSystem = field(repr=False, compare=False)

    @property
    def w2(self) -> AnalyticSignal:
        """``w^2(t) = e^{-sigma M t} mu sin^2(t) / pi``."""
        m = self.mu.shape[0]
        half = (self.mu / (2.0 * math.pi))[None, :]  # mu sin^2 t / pi = mu (1 - cos 2t) / (2 pi)
        series = TrigSeries(np.array([0.0, 2.0]), np.zeros((2, m)), np.vstack([half, -half]))
        return AnalyticSignal.exp_times(
            system_data(self.system).exp_M_form, -self.sigma, 0.0, series
        )

    @property
    def u1(self) -> AnalyticSignal:
        """``u^1 = 0``."""
        return AnalyticSignal.zero(self.mu.shape[0])

    @property
    def u2(self) -> AnalyticSignal:
        """``u^2 = F_{sigma Q}^{-1}[w^2]`` (Lemma 3), built on access."""
        return F_Q_inverse(self.sigma * system_data(self.system).Q_matrix, self.w2)

    def control(self, eps: float) -> AnalyticSignal:
        """``u = eps u^1 + eps^2 u^2 = eps^2 u^2``."""
        # u2 = F^{-1}[w2] = (-sigma Q + X) e^{X t} p(t) + e^{X t} p_dot(t), X = -sigma M,
        # p(t) = mu (1 - cos 2t) / (2 pi): two terms sharing one exponential
        # (the terms built directly: the signal (L @ exp_times(p)) + exp_times(p_dot))
        data = system_data(self.system)
        c = (eps * eps / (2.0 * math.pi)) * self.mu
        m = c.shape[0]
        cosines = np.empty((2, m))
        cosines[0] = c
        cosines[1] = -c
        p = TrigSeries(_NU_0_2, np.zeros((2, m)), cosines)
        p_dot = TrigSeries(_NU_2, (2.0 * c)[None, :], np.zeros((1, m)))
        X = -self.sigma * data.M_matrix
        L = -self.sigma * data.Q_matrix + X
        exponential, kappa = data.exp_M_form, float(-self.sigma)
        return AnalyticSignal(
            m,
            (_Term(L, exponential, kappa, 0.0, p), _Term(None, exponential, kappa, 0.0, p_dot)),
        )

    def b2(self, t: Array) -> Array:
        """``b^2(t) = B u^2(t)``, shape ``(len(t), n)``."""
        return self.u2(np.atleast_1d(t)) @ self.B.T


def configuration_inversion(
    system: MechanicalSystem, sigma: float, mu: Array
) -> ConfigurationInversion:
    """Proposition 8: ``configuration_inversion(sigma, mu) = (0, b^2)``.

    Args:
        system: a mechanical system satisfying Assumptions 1 and 4.
        sigma: the speed along ``xi_re``.
        mu: ``(m,)``, the desired configuration change ``B mu`` (at second order).

    Returns:
        A :class:`ConfigurationInversion`.

    Raises:
        ValueError: naming the failing assumption, or for bad ``sigma``/``mu``.
    """
    data = system_data(system)
    data.require(system, ASSUMPTIONS)
    sigma = finite("sigma", sigma)
    mu = finite_array("mu", mu, (system.m,))
    mu.setflags(write=False)
    return ConfigurationInversion(sigma=sigma, mu=mu, B=data.B, system=system)
