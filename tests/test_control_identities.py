"""The identities asserted by Propositions 7 and 8, checked by direct numerical quadrature of the
perturbation formulas of Proposition 2 (an adaptive ODE solver integrates the defining integrals,
using the system's own symmetric product and the group's Ad; nothing of the closed forms is reused).

For ``b^1 = B u^1``, ``b^2 = B u^2`` on ``[0, 2 pi]``:

* ``x' = sigma A_re x + b^1``                               -> ``x = bar b1^sigma``;
* ``y' = sigma A_re y - 1/2 <x : x> + b^2``                  -> ``y(2pi)`` = left side of (7);
* ``p' = Ad_{exp(t sigma xi_re)} x``                        -> ``p(2pi)`` = left side of (8);
* ``v' = sigma A_re v + b^2``, ``q' = Ad_{exp(t sigma xi_re)} v`` -> Proposition 8's second identity.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from releq_gym.control import configuration_inversion, speed_inversion
from releq_gym.systems import planar_body, satellite

PI = math.pi

SYSTEMS = {
    "planar": planar_body(),
    "planar_2_0.5_0.7": planar_body(2.0, 0.5, 0.7),
    "satellite_123": satellite((1.0, 2.0, 3.0)),
    "satellite_1_2_2.5": satellite((1.0, 2.0, 2.5)),
    "satellite_2_1_4": satellite((2.0, 1.0, 4.0)),
}


def perturbation_integrals(system, sigma, u1, u2):
    """Integrate Proposition 2's defining integrals; returns (y(2pi), p(2pi), v(2pi), q(2pi))."""
    n = system.n
    A = np.array(system.A_re)
    B = np.array(system.B)
    G = system.group
    xi_re = system.xi_re

    def rhs(t, s):
        x, y, p, v, q = s.reshape(5, n)
        Ad = G.Ad(G.exp(t * sigma * xi_re))
        b1 = B @ u1(t)
        b2 = B @ u2(t)
        return np.concatenate(
            [
                sigma * A @ x + b1,
                sigma * A @ y - 0.5 * system.symmetric_product(x, x) + b2,
                Ad @ x,
                sigma * A @ v + b2,
                Ad @ v,
            ]
        )

    sol = solve_ivp(rhs, (0.0, 2 * PI), np.zeros(5 * n), method="DOP853", rtol=1e-12, atol=1e-13)
    assert sol.success
    x, y, p, v, q = sol.y[:, -1].reshape(5, n)
    return x, y, p, v, q


ETAS = [np.array([0.0, 0.0, 1.0]), np.array([0.3, -0.7, 0.5]), np.array([-1.2, 0.4, -0.9])]


@pytest.mark.parametrize("name", list(SYSTEMS))
@pytest.mark.parametrize("sigma", [0.0, 1e-6, 0.3, -0.45, 1.7])
def test_speed_inversion_identities_7_and_8(name, sigma):
    system = SYSTEMS[name]
    for eta in ETAS[1:] if sigma in (1e-6, -0.45) else ETAS:
        result = speed_inversion(system, sigma, eta)
        x, y, p, _, _ = perturbation_integrals(system, sigma, result.u1, result.u2)
        scale = max(1.0, float(np.abs(result.w1_sine_amplitudes).max()) ** 2)
        np.testing.assert_allclose(x, 0.0, atol=1e-9 * scale)  # bar b1^sigma(2pi) = B w1(2pi) = 0
        np.testing.assert_allclose(y, eta, atol=1e-9 * scale, err_msg="identity (7)")
        np.testing.assert_allclose(p, 0.0, atol=1e-9 * scale, err_msg="identity (8)")


@pytest.mark.parametrize("name", list(SYSTEMS))
@pytest.mark.parametrize("sigma", [0.0, 0.3, -0.8, 1.7])
def test_configuration_inversion_identities(name, sigma):
    system = SYSTEMS[name]
    for mu in (np.array([1.0, 0.0]), np.array([-0.4, 0.9])):
        result = configuration_inversion(system, sigma, mu)
        _, y, _, v, q = perturbation_integrals(system, sigma, result.u1, result.u2)
        np.testing.assert_allclose(y, 0.0, atol=1e-10, err_msg="no velocity change")
        np.testing.assert_allclose(
            v, 0.0, atol=1e-10, err_msg="bar b2^sigma(2 pi) = B w2(2 pi) = 0"
        )
        np.testing.assert_allclose(
            q, system.B @ mu, atol=1e-10, err_msg="configuration change B mu"
        )


def test_lemma3_bar_of_Bu_is_Bw():
    """Lemma 3 second part: bar{B u}^sigma(t) = B w(t) with w = F_{sigma Q}[u] (needs A_re B = B Q)."""
    for system in (satellite((1.0, 2.0, 2.5)), planar_body(2.0, 0.5, 0.7)):
        sigma = 0.6
        result = speed_inversion(system, sigma, np.array([0.1, 0.2, 0.7]))
        A, B = np.array(system.A_re), np.array(system.B)
        t_eval = np.linspace(0.5, 2 * PI, 5)
        sol = solve_ivp(
            lambda t, x: sigma * A @ x + B @ result.u1(t),
            (0, 2 * PI),
            np.zeros(3),
            method="DOP853",
            rtol=1e-12,
            atol=1e-13,
            t_eval=t_eval,
        )
        np.testing.assert_allclose(sol.y.T, result.w1(t_eval) @ B.T, atol=1e-10)


def test_confusing_A_re_with_ad_would_be_caught():
    """The identities are sensitive: with A_re and ad swapped (the blind spot) (7) fails at J = (1, 2, 2.5)."""
    system = satellite((1.0, 2.0, 2.5))
    sigma, eta = 0.5, np.array([0.3, -0.2, 1.0])
    result = speed_inversion(system, sigma, eta)
    A, B = np.array(system.ad_xi_re), np.array(system.B)  # wrong matrix on purpose

    def rhs(t, s):
        x, y = s.reshape(2, 3)
        return np.concatenate(
            [
                sigma * A @ x + B @ result.u1(t),
                sigma * A @ y - 0.5 * system.symmetric_product(x, x) + B @ result.u2(t),
            ]
        )

    sol = solve_ivp(rhs, (0, 2 * PI), np.zeros(6), method="DOP853", rtol=1e-11, atol=1e-12)
    assert np.abs(sol.y[3:, -1] - eta).max() > 1e-3
