"""Reference values of the paper's worked examples (provenance: Nordkvist & Bullo, Examples 12 and 13,
computed by hand from the printed data), Definition 4's span test, the closed-form
exponentials, Lemma 3 and the assumption checks of ``releq_gym.control``."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate as si
import scipy.linalg as sl

from releq_gym.control import (
    F_Q,
    F_Q_inverse,
    SpectralExponential,
    change_speed_steps,
    configuration_inversion,
    exponential_moments,
    forcing_frequencies,
    lambda_of_Z,
    speed_control,
    speed_inversion,
)
from releq_gym.lie import SO3
from releq_gym.mechanics import MechanicalSystem
from releq_gym.systems import planar_body, satellite

PI = math.pi


# ----------------------------------------------------------------------------- Example 12
def test_example12_matrices():
    P = planar_body()
    np.testing.assert_allclose(P.A_re, [[0, 0, 0], [1, 0, 0], [0, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(P.Q, [[0, -1], [0, 0]], atol=1e-15)
    np.testing.assert_allclose(P.M, [[0, -1], [0, 0]], atol=1e-15)
    b1, b2 = P.B.T
    np.testing.assert_allclose(P.symmetric_product(b1, b1), 0, atol=1e-15)
    np.testing.assert_allclose(P.symmetric_product(b2, b2), [0, 2, 0], atol=1e-15)
    np.testing.assert_allclose(P.symmetric_product(b1, b2), [0, 0, -1], atol=1e-15)


def test_example12_speed_inversion_values():
    """sigma = 0.5, eta = 2 e3: Z12 = 2, z = 0, alpha21 = 1 (others 0), beta12 = 2,
    gamma21 = -lambda21 / beta12, chi = (pi h (lambda21^2 + gamma21^2) / J, 0) = (0.795775, 0)."""
    result = speed_inversion(planar_body(), 0.5, [0.0, 0.0, 2.0])
    np.testing.assert_allclose(result.z, 0.0, atol=1e-14)
    np.testing.assert_allclose(result.Z, [[0, 2], [0, 0]], atol=1e-14)
    np.testing.assert_allclose(result.lam, [[0, math.sqrt(2)], [math.sqrt(2) / PI, 0]], rtol=1e-14)
    np.testing.assert_array_equal(result.alpha, [[0, 0], [1, 0]])
    np.testing.assert_array_equal(result.beta, [[0, 2], [2, 0]])
    lambda21 = math.sqrt(2) / PI
    gamma21 = -lambda21 / 2
    np.testing.assert_allclose(result.gamma, [[0, 0], [gamma21, 0]], atol=1e-13)
    np.testing.assert_allclose(result.chi, [PI * (lambda21**2 + gamma21**2), 0.0], atol=1e-12)
    assert result.chi[0] == pytest.approx(0.795775, abs=1e-6)


@pytest.mark.parametrize("mass,inertia,arm", [(1.0, 1.0, 1.0), (2.0, 0.5, 0.7), (0.8, 3.0, 1.9)])
def test_example12_chi_formula_general_parameters(mass, inertia, arm):
    """Example 12 at other (m, J, h): alpha21 = 1, gamma21 = -lambda21/beta, chi1 = pi h (lambda21^2 + gamma21^2)/J."""
    P = planar_body(mass, inertia, arm)
    eta = np.array([0.0, 0.0, 1.3])
    result = speed_inversion(P, 0.4, eta)
    lam21 = result.lam[1, 0]
    beta = result.beta[0, 1]
    assert result.alpha[1, 0] == 1 and beta == 2
    np.testing.assert_allclose(result.gamma[1, 0], -lam21 / beta, rtol=1e-12)
    expected = PI * arm * (lam21**2 + result.gamma[1, 0] ** 2) / inertia
    np.testing.assert_allclose(result.chi, [expected, 0.0], atol=1e-12 * max(1, expected))


def test_example12_at_sigma_zero_all_alpha_vanish():
    freq = forcing_frequencies(planar_body(), 0.0)
    np.testing.assert_array_equal(freq.alpha, 0)
    assert freq.beta[0, 1] == 1
    result = speed_inversion(planar_body(), 0.0, [0, 0, 2.0])
    np.testing.assert_array_equal(result.gamma, 0)


@pytest.mark.parametrize(
    "sigma,alpha21,beta12",
    [
        (0.0, 0, 1),
        (1e-13, 0, 1),
        (-1e-13, 0, 1),
        (1e-6, 1, 2),
        (-1e-6, 1, 2),
        (1e-3, 1, 2),
        (0.5, 1, 2),
    ],
)
def test_span_tolerance_small_sigma(sigma, alpha21, beta12):
    """Remark 6: the span test flips at |sigma| ~ span_tol; just above, alpha21 = 1 (and gamma21
    stays O(1), equal to -lambda21/2 at every sigma != 0)."""
    P = planar_body()
    freq = forcing_frequencies(P, sigma)
    assert (
        freq.alpha[1, 0] == alpha21
        and freq.alpha[0, 0] == freq.alpha[0, 1] == freq.alpha[1, 1] == 0
    )
    assert freq.beta[0, 1] == beta12
    result = speed_inversion(P, sigma, [0, 0, 2.0])
    if alpha21:
        np.testing.assert_allclose(result.gamma[1, 0], -result.lam[1, 0] / 2, rtol=1e-6)


def test_lambda_of_Z():
    Z = np.array([[5.0, -4.0, 9.0], [7.0, 0.0, 0.25], [1.0, 2.0, 3.0]])
    lam = lambda_of_Z(Z)
    np.testing.assert_allclose(np.diag(lam), 0)
    for j in range(3):
        for k in range(j + 1, 3):
            assert lam[j, k] * lam[k, j] * PI == pytest.approx(Z[j, k])
            assert lam[k, j] == pytest.approx(math.sqrt(abs(Z[j, k])) / PI)
    assert lambda_of_Z(np.zeros((2, 2))).tolist() == [[0, 0], [0, 0]]


# ----------------------------------------------------------------------------- Example 13
def test_example13_matrices():
    S = satellite((1.0, 2.0, 3.0))
    np.testing.assert_allclose(S.A_re, [[0, -1, 0], [1, 0, 0], [0, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(S.Q, [[0, -0.5], [2, 0]], atol=1e-15)
    b1, b2 = S.B.T
    np.testing.assert_allclose(S.symmetric_product(b1, b1), 0, atol=1e-15)
    np.testing.assert_allclose(S.symmetric_product(b2, b2), 0, atol=1e-15)
    np.testing.assert_allclose(S.symmetric_product(b1, b2), [0, 0, 1 / 6], atol=1e-15)


@pytest.mark.parametrize("J", [(1.0, 2.0, 3.0), (1.0, 2.0, 2.5), (2.0, 1.0, 1.5), (1.0, 3.0, 1.2)])
def test_example13_general_inertia(J):
    """a12 = (J2 - J3)/J1, a21 = (J3 - J1)/J2; Q = [[0, (J2-J3)/J2], [(J3-J1)/J1, 0]];
    <b1:b2> = (J2 - J1)/(J1 J2 J3) e3; M = [[0, -J1/J2], [J2/J1, 0]]."""
    J1, J2, J3 = J
    S = satellite(J)
    np.testing.assert_allclose(
        S.A_re, [[0, (J2 - J3) / J1, 0], [(J3 - J1) / J2, 0, 0], [0, 0, 0]], atol=1e-14
    )
    np.testing.assert_allclose(S.Q, [[0, (J2 - J3) / J2], [(J3 - J1) / J1, 0]], atol=1e-14)
    np.testing.assert_allclose(S.M, [[0, -J1 / J2], [J2 / J1, 0]], atol=1e-14)
    np.testing.assert_allclose(
        S.symmetric_product(S.B[:, 0], S.B[:, 1]), [0, 0, (J2 - J1) / (J1 * J2 * J3)], atol=1e-14
    )


def test_nondegenerate_satellite_breaks_the_blind_spot():
    """At J = (1, 2, 2.5), A_re != ad_{xi_re} and Q != M (the default parameters hide this)."""
    S = satellite((1.0, 2.0, 2.5))
    assert np.abs(S.A_re - S.ad_xi_re).max() > 0.1
    assert np.abs(S.Q - S.M).max() > 0.1


def test_satellite_frequencies():
    freq = forcing_frequencies(satellite(), 0.3)
    assert freq.r == 2 and freq.n_frequencies == 5
    np.testing.assert_array_equal(freq.alpha, [[1, 0], [2, 0]])
    assert freq.beta[0, 1] == 3


# ----------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize(
    "X",
    [
        planar_body().A_re,
        satellite().A_re,
        satellite((1.0, 2.0, 2.5)).A_re,
        satellite((1.0, 2.0, 2.0)).A_re,  # nilpotent 2x2 block: defective
        planar_body().Q,
        np.array([[0.3, 1.0, 0.0], [0.0, 0.3, 1.0], [0.0, 0.0, 0.3]]),  # one Jordan block of size 3
        np.array([[1.0, 2.0], [-0.5, -1.2]]),
        np.zeros((2, 2)),
    ],
)
def test_spectral_exponential_matches_expm_and_quadrature(X):
    E = SpectralExponential(X)
    tau = np.linspace(-6.0, 6.0, 7)
    for t, value in zip(tau, E(tau)):
        np.testing.assert_allclose(value, sl.expm(t * X), rtol=1e-10, atol=1e-11)
    # reference: 160-point Gauss-Legendre with scipy's expm at every node
    x, w = np.polynomial.legendre.leggauss(160)
    s = PI * (x + 1.0)
    for reverse in (False, True):
        nodes = np.array([sl.expm(0.7 * ((2 * PI - si_) if reverse else si_) * X) for si_ in s])
        for kind, f in (("sin", np.sin), ("cos", np.cos)):
            nu = np.array([0.0, 1.0, 2.5, 4.0])
            got = E.trig_integral(0.7, 2 * PI, nu, kind, reverse)
            for k, freq in enumerate(nu):
                ref = PI * np.einsum("s,sij->ij", w * f(freq * s), nodes)
                np.testing.assert_allclose(got[k], ref, rtol=1e-9, atol=1e-10)


@pytest.mark.filterwarnings(
    "ignore:The occurrence of roundoff error"
)  # the quad reference at 1e-13
def test_exponential_moments():
    a = np.array([0.0, 0.1j, 0.5 + 0.3j, 2j, -3.0, 1e-9, 0.99 / (2 * PI), 1.01 / (2 * PI)])
    T = 2 * PI
    moments = exponential_moments(a, T, 3)
    for i, value in enumerate(a):
        for p in range(4):
            ref = si.quad(lambda s: (s**p * np.exp(value * s)).real, 0, T, epsabs=1e-13, limit=200)[
                0
            ]
            ref += (
                1j
                * si.quad(lambda s: (s**p * np.exp(value * s)).imag, 0, T, epsabs=1e-13, limit=200)[
                    0
                ]
            )
            assert abs(moments[p, i] - ref) <= 1e-10 * max(1.0, abs(ref))


def test_lemma3_forward_and_inverse():
    """Lemma 3: F_{sigma Q}[F_{sigma Q}^{-1} w] = w, for the w^1 of Proposition 7."""
    for system in (planar_body(), satellite((1.0, 2.0, 2.5))):
        si_ = speed_inversion(system, 0.7, np.array([0.2, -0.1, 0.8]))
        sigmaQ = 0.7 * system.Q
        u = F_Q_inverse(sigmaQ, si_.w1)
        t = np.array([0.3, 1.7, 2 * PI])
        np.testing.assert_allclose(F_Q(sigmaQ, u, t), si_.w1(t), atol=1e-11)
        np.testing.assert_allclose(u(t), si_.u1(t), atol=1e-13)


def test_lemma3_rejects_nonzero_initial_value():
    from releq_gym.control import AnalyticSignal, TrigSeries

    w = AnalyticSignal.trig(TrigSeries(np.array([0.0]), np.zeros((1, 2)), np.ones((1, 2))))
    with pytest.raises(ValueError, match="w\\(0\\) = 0"):
        F_Q_inverse(np.zeros((2, 2)), w)


def test_controls_derivative_exact():
    """Derivatives of the analytic signals match centred differences (they are not computed so)."""
    si_ = speed_inversion(satellite((1.0, 2.0, 2.5)), 0.4, np.array([0.1, 0.3, 1.0]))
    ci = configuration_inversion(satellite((1.0, 2.0, 2.5)), 0.4, np.array([0.5, -0.2]))
    t = np.linspace(0.1, 6.0, 9)
    h = 1e-5
    for signal in (si_.u1, si_.u2, ci.u2, ci.w2):
        d = signal.derivative()
        np.testing.assert_allclose(d(t), (signal(t + h) - signal(t - h)) / (2 * h), atol=1e-7)


# ----------------------------------------------------------------------------- assumptions
def test_assumption_failures_are_named():
    one_force = MechanicalSystem(
        SO3, np.diag([1.0, 2.0, 3.0]), np.eye(3)[:, :1], np.array([0, 0, 1.0])
    )
    with pytest.raises(ValueError, match="assumption 1"):
        speed_inversion(one_force, 0.3, np.zeros(3))
    with pytest.raises(ValueError, match="assumption 1"):
        configuration_inversion(one_force, 0.3, np.zeros(1))
    full = MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), np.eye(3), np.array([0, 0, 1.0]))
    with pytest.raises(ValueError, match="standing"):
        speed_control(full, 0.1, 1.0, 1, 0.3, np.eye(3), np.array([0, 0, 0.3]))
    with pytest.raises(ValueError, match="standing"):
        next(change_speed_steps(full, 0.1, 0.3, 1.0, np.eye(3), np.eye(3), np.array([0, 0, 0.3])))


def test_bad_arguments():
    P = planar_body()
    g = np.eye(3)
    xi = np.array([0, 0, 0.3])
    for eps in (0.0, -0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="eps"):
            next(change_speed_steps(P, eps, 0.3, 1.0, g, g, xi))
    with pytest.raises(ValueError, match="sigma"):
        next(change_speed_steps(P, 0.1, float("inf"), 1.0, g, g, xi))
    with pytest.raises(ValueError, match="eta"):
        speed_inversion(P, 0.3, np.zeros(2))
    with pytest.raises(ValueError, match="mu"):
        configuration_inversion(P, 0.3, np.zeros(3))
    with pytest.raises(ValueError, match="n_primitives"):
        speed_control(P, 0.1, 1.0, -1, 0.3, g, xi)
    with pytest.raises(ValueError, match="rho"):
        speed_control(P, 0.1, [1.0, 2.0], 3, 0.3, g, xi)
    with pytest.raises(ValueError, match="xi"):
        next(change_speed_steps(P, 0.1, 0.3, 1.0, g, g, np.zeros(2)))


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda s: speed_inversion(s, float("nan"), np.zeros(3)), "sigma must be finite"),
        (lambda s: speed_inversion(s, 0.1, np.zeros(2)), "eta must be a finite array of shape"),
        (lambda s: speed_inversion(s, 0.1, [0.0, np.inf, 0.0]), "eta must be a finite array"),
        (lambda s: configuration_inversion(s, 0.1, [1.0, np.inf]), "mu must be a finite array"),
        (lambda s: configuration_inversion(s, "x", [1.0, 0.0]), "sigma must be finite"),
    ],
)
def test_bad_arguments_name_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call(satellite())
